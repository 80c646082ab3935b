# The paper setup with a small depth image that trains on a CPU.
camera:
  width: 64
  height: 36
