"""The 20 defect classes of the issue "Hostile inputs and faults, second round", and which of them a
defect found by the fuzzer belongs to (to measure the oracle on the code before the fixes)."""

from __future__ import annotations

from fuzz.harness import Case, Verdict

CLASSES = {
    1: "a track's name decides where track show writes",
    2: "YAML alias trees blow up (time, memory, error messages)",
    3: "no cap on obstacle count",
    4: "no memory estimate before allocating",
    5: "eval of a checkpoint whose run has no tb/ fails",
    6: "duplicate YAML keys accepted",
    7: "the last finite checkpoint of a diverged run is not finite",
    8: "replay decompression bomb",
    9: "double Ctrl-C loses the save",
    10: "full disk: tracebacks, truncated outputs",
    11: "hand-edited or truncated replay files crash replay",
    12: "a 300-character or NUL track name is a traceback",
    13: "an integer of more than 4300 digits is a traceback",
    14: "--config and --run-dir silently ignored with --resume",
    15: "a refused train leaves its .lock",
    16: "damaged progress.jsonl / meta.json tracebacks; empty config.yaml read as defaults",
    17: "a checkpoint with NaN weights exports without a word",
    18: "1.5e0 refused in a track while configs accept it",
    19: "an unsafe pickle given to eval is not called unsafe",
    20: "Gymnasium: raw errors for out-of-range seeds, string or sparse actions",
}


def classify(case: Case, verdict: Verdict) -> list[int]:
    """The issue's defect classes ``verdict`` (a defect) is an instance of; [] for a new kind."""
    notes = " ".join(case.notes)
    detail = verdict.detail
    kinds = set(verdict.defects)
    argv = case.args.get("argv", [])
    out: list[int] = []
    if case.format == "track" and "write outside" in kinds:
        out.append(1)
    blowup = kinds & {"slow", "memory", "output flood", "long message", "timeout", "crash"}
    if ("laughs" in notes or "alias" in notes) and (blowup or "anchors and aliases" in detail):
        out.append(2)
    if "obstacles" in notes and case.format == "track" and (blowup or "at most 1000" in detail
                                                            or "collision primitives" in detail):
        out.append(3)
    if "memory" in kinds and (case.format in ("cli", "gym", "train_config") or "num_envs" in notes):
        out.append(4)
    if case.format == "checkpoint" and "without tb" in notes and "false refusal" in kinds:
        out.append(5)
    if "a key given twice" in detail:
        out.append(6)
    if "a saved checkpoint is finite" in detail or "refuses a checkpoint that is not finite" in detail:
        out.append(7)
    if case.format == "replay" and "MiB of zeros" in notes:
        out.append(8)
    if case.format == "interrupt" and "an interrupted run saves its last iteration" in detail:
        out.append(9)
    if case.format == "disk":
        out.append(10)
    if case.format == "replay" and "MiB of zeros" not in notes and kinds & {"traceback", "silent accept"}:
        out.append(11)
    if case.format == "track" and "name " in notes and kinds & {"traceback", "silent accept"} and \
            ("characters" in detail or "Error" in detail):
        out.append(12)
    if "4300" in detail and ("traceback" in kinds or "silent accept" in kinds):
        out.append(13)
    if "with --resume" in detail and "silent accept" in kinds:
        out.append(14)
    if "a refused train leaves no lock" in detail:
        out.append(15)
    if case.format == "run_dir" and (("progress" in notes or "meta" in notes) and "traceback" in kinds
                                     or "empty config.yaml" in detail):
        out.append(16)
    if "NaN or inf weights" in detail and "export" in argv:
        out.append(17)
    if case.format == "track" and "respell" in notes and "false refusal" in kinds:
        out.append(18)
    if case.format == "checkpoint" and "names none of" in detail:
        out.append(19)
    if case.format == "gym":
        out.append(20)
    return out
