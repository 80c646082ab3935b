env_preset: depth
num_envs: 256
env:
  episode:
    mode: segment
    track: kebab
    max_steps: 200
    append_dummy_dist: 10.0
    obstacles: true
    only_obstacles: null
    mirror: false
    collision_samples: 4
  obs:
    pos_max: 40.0
    vel_max: 20.0
    ang_vel_max: 12.0
    corner_dist_max: 20.0
    camera: true
  rewards:
    weights:
      progress: 1.0
      perception: 0.02
      command: 1.0
      collision: -10.0
      guidance: 1.0
      waypoint: 5.0
      timeout: -10.0
      lin_vel: 1.0
    k_cam: -10.0
    k_cmd_rate: -0.0004
    k_cmd_diff: -0.0002
    guidance_x_thresh: 3.0
    guidance_rejection: 2.0
    guidance_width_front: 0.5
    guidance_width_back: 0.2
    k_vel_lateral: -0.001
    k_vel_backward: -0.005
  init:
    along_line:
    - 0.0
    - 0.25
    lateral_max: 2.0
    roll_max: 1.57
    line_attitude_prob: 0.5
    lin_vel_max: 2.0
    ang_vel_max: 2.0
    aer_max: 0.5
    throttle:
    - -1.0
    - 0.0
    spawn_tries: 4
  sim:
    dt: 0.004
    substeps: 10
    gravity: 9.81
    integrator: euler
    rotor_init: zero
    floor_z: null
    safe_action:
    - 0.0
    - 0.0
    - -1.0
    - 0.0
    compile: true
    backend: torch
    warp_cpu_threads: 1
    body:
      mass: 0.76
      inertia:
      - 0.0025
      - 0.0021
      - 0.0043
      arm_length: 0.125
      front_arm_angle: 1.780236
    rotors:
      rpm_coef_quad: -13421.95
      rpm_coef_lin: 37877.42
      thrust_coef_quad: 2.1549e-08
      thrust_coef_lin: -4.5101e-05
      torque_coef_quad: 4.74078e-10
      torque_coef_lin: -9.92222e-07
      time_constant_up: 0.033
      time_constant_down: 0.033
      rotor_inertia: 9.3575e-06
      directions:
      - 1.0
      - -1.0
      - -1.0
      - 1.0
      extra_step_delay: true
    drag:
      air_density: 1.204
      area_trans:
      - 0.015
      - 0.015
      - 0.03
      area_rot:
      - 0.01
      - 0.01
      - 0.01
      c0:
      - 1.04
      - 1.04
      - 1.04
      c1:
      - 0.0
      - 0.0
      - 0.0
      c2:
      - 0.0
      - 0.0
      - 0.0
      c3:
      - 0.0
      - 0.0
      - 0.0
    controller:
      center_rate_dps:
      - 100.0
      - 100.0
      - 100.0
      max_rate_dps:
      - 670.0
      - 670.0
      - 670.0
      expo:
      - 0.0
      - 0.0
      - 0.0
      kp:
      - 70.0
      - 70.0
      - 125.0
      ki:
      - 0.5
      - 0.5
      - 25.0
      kd:
      - 1.0
      - 1.0
      - 0.0
      iterm_limit: 5.0
      d_lpf_hz: 1000.0
      pid_sum_limit: 1000.0
      mixer_scale: 1000.0
      thrust_linearization: 0.4
      idle: 0.05
    randomization:
      mass_scale:
      - 1.0
      - 1.0
      inertia_scale:
      - 1.0
      - 1.0
      thrust_scale:
      - 1.0
      - 1.0
      motor_tau_scale:
      - 1.0
      - 1.0
  world:
    description: 'flat-depth training: level 4 with per-env obstacle density U(0,
      1)'
    generator:
      num_waypoints: 6
      size_range:
      - 1.0
      - 2.0
      init_roll_range:
      - -0.3
      - 0.3
      init_pitch_range:
      - -0.3
      - 0.3
      init_yaw_range:
      - -3.14
      - 3.14
      psi_range:
      - -1.0
      - 1.0
      theta_range:
      - -0.4
      - 0.4
      alpha_range:
      - -3.14
      - 3.14
      gamma_range:
      - 0.0
      - 0.3
      r_range:
      - 3.0
      - 18.0
      gate_flag: 1
      anchor_id: 1
      anchor_pos:
      - 0.0
      - 0.0
      - 20.0
      mix:
        share: 0.5
        psi_range:
        - -1.57
        - 1.57
        theta_range:
        - -0.8
        - 0.8
        gamma_range:
        - 0.0
        - 0.8
        r_range:
        - 3.0
        - 8.0
      kinds:
        zigzag:
          share: 0.08
          r_range:
          - 3.0
          - 6.0
          turn_range:
          - 0.5
          - 1.6
          climb_range:
          - -0.2
          - 0.2
        wide_entry:
          share: 0.07
          angle_range:
          - 0.8
          - 2.1
          exit_range:
          - -0.3
          - 0.3
          r_range:
          - 4.0
          - 10.0
          climb_range:
          - -0.2
          - 0.2
        small_gates:
          share: 0.05
          size_range:
          - 1.0
          - 1.0
        vertical:
          share: 0.05
          steep_range:
          - 0.6
          - 1.1
          climb_range:
          - -0.2
          - 0.2
          turn_range:
          - -1.0
          - 1.0
          r_range:
          - 4.0
          - 8.0
          floor_share: 0.5
        low:
          share: 0.05
          ground_gap:
          - 0.3
          - 1.0
          bounds_gap:
          - 1.0
          - 3.0
        line_poles:
          share: 0.08
          radius:
          - 0.05
          - 0.3
          length:
          - 3.0
          - 8.0
          offset: 0.3
          tilt: 0.3
        frames:
          share: 0.04
          border:
          - 1.0
          - 3.0
          depth: 0.2
        cages:
          share: 0.04
        walls:
          share: 0.04
        approach: 1.0
        share_scale: 0.5
    obstacles:
      num_trees: 8
      num_walls: 24
      num_orbit:
        box: 10
        capsule: 10
        wireframe: 10
        cylinder: 10
        hollow_cuboid: 10
        sphere: 10
      sizes:
        box:
        - 0.3
        - 2.0
        capsule_radius:
        - 0.3
        - 1.0
        capsule_length:
        - 0.3
        - 1.0
        wireframe:
        - 0.3
        - 2.0
        wireframe_bar:
        - 0.2
        - 0.4
        cylinder_radius:
        - 0.1
        - 1.0
        cylinder_length:
        - 0.2
        - 2.0
        hollow_depth:
        - 0.1
        - 0.25
        hollow_inner:
        - 0.5
        - 1.4
        hollow_extra:
        - 0.2
        - 0.6
        sphere_radius:
        - 0.3
        - 1.0
        wall_lo:
        - 0.2
        - 1.5
        - 1.5
        wall_hi:
        - 0.2
        - 2.5
        - 2.5
      tree_density: 1.0
      wall_density: 1.0
      orbit_density: 1.0
      extra_clearance: 0.0
      wall_dist_scale: 1.0
      std_dev_scale: 1.0
      blocker_share: 0.5
      blocker_offset: 0.8
      blocker_margin: 0.5
      density_scale:
      - 0.0
      - 1.0
      ground: true
      ground_dist:
      - -1.5
      - 2.0
      ground_z_min: -20.0
      gate_depth: 0.15
      gate_bar_width: 0.225
      gate_bar_length: 2.0
      fixed_blueprints: false
      blueprint_seed: 0
      tree:
        trunk_length:
        - 6.6
        - 10.0
        trunk_radius:
        - 0.15
        - 0.225
        trunk_lean_deg:
        - 17.0
        - 32.0
        primary_length:
        - 2.0
        - 5.9
        primary_radius:
        - 0.051
        - 0.144
        primary_attach:
        - 0.2
        - 0.7
        primary_elevation_deg:
        - 40.0
        - 75.0
        secondary_length:
        - 0.7
        - 3.5
        secondary_radius:
        - 0.04
        - 0.084
        secondary_attach:
        - 0.3
        - 0.9
        secondary_spread_deg:
        - 25.0
        - 50.0
      dressing:
        cage_share: 0.0
        cage_gap:
        - 0.5
        - 2.0
        cage_length:
        - 2.0
        - 5.0
        cage_bar:
        - 0.3
        - 1.0
        pole_share: 0.0
        pole_dist:
        - 1.5
        - 4.0
        pole_offset: 0.5
        pole_radius:
        - 0.1
        - 0.4
        pole_length:
        - 2.0
        - 4.0
    bounds_lo:
    - -120.0
    - -120.0
    - -60.0
    bounds_hi:
    - 120.0
    - 120.0
    - 100.0
    bounds_margin:
    - 0.0
    - 0.0
  camera:
    width: 16
    height: 9
    hfov_deg: 90.0
    max_depth: 20.0
    mount_pos_b:
    - 0.08
    - 0.0
    - 0.015
    tilt_deg: 30.0
    mount_pos_range:
    - 0.01
    - 0.0
    - 0.01
    tilt_range_deg: 5.0
    backend: warp
    supersample: 4
    cpu_threads: 1
    torch_chunk: 262144
  drone_box:
    size:
    - 0.2869
    - 0.3238
    - 0.05
    center_b:
    - 0.0
    - 0.0
    - 0.015
  randomize_dynamics: false
encoder:
  kind: flat
  near: 0.5
  weights: ''
  sample_latent: true
  batch_size: 512
policy:
  hidden_dims:
  - 512
  - 256
  - 128
  - 64
  activation: elu
  init_log_std: -1.2
  train_precision: float32
  separate_critic: false
  warm_start: experiments/structured/stage4_structured.pt
  warm_start_std: true
ppo:
  num_steps_per_env: 200
  minibatch_size: 12800
  num_learning_epochs: 5
  learning_rate: 0.001
  schedule: adaptive
  desired_kl: 0.016
  lr_min: 1.0e-06
  lr_max: 0.01
  gamma: 0.99
  lam: 0.95
  clip_param: 0.2
  value_loss_coef: 2.0
  clip_value_loss: true
  entropy_coef: 0.0
  bounds_loss_coef: 0.0001
  bounds_soft: 1.1
  max_grad_norm: 1.0
  reward_scale: 0.1
  normalize_value: true
  normalize_advantage: true
  bootstrap_time_outs: false
run:
  iterations: 100
  save_interval: 5
  keep_checkpoints: 1000
  naive: false
  respawn: false
  seed: 0
  progress_bar: false
  torch_threads: 1
curriculum:
  enabled: true
  start: 0.65
  step: 0.05
  up: 0.5
  down: 0.3
analytic:
  enabled: false
  backward: simulator
  horizon: 32
  gradient_decay: 0.9
  learning_rate: 0.0003
  safe: 0.6
  gate_margin: 0.3
  gate_lead: 1.0
  weights:
    progress: 1.0
    obstacle: 2.0
    ground: 2.0
    bounds: 2.0
    smooth: 0.02
    action_bound: 1.0
  critic: false
  gamma: 0.99
  lam: 0.95
  crash_cost: 10.0
  critic_learning_rate: 0.001
  critic_hidden_dims:
  - 128
  - 64
  critic_epochs: 4
  critic_minibatches: 4
