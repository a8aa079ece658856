#!/usr/bin/env python3
"""Regenerates tests/fuzz/corpus/model_file/ with a build's handretarget-train.

    python3 tests/fuzz/corpus/make_model_file_seeds.py build/apps/train/handretarget-train

Tiny models trained for one epoch on 300 synthetic rows, each written in three input forms of
model_file_fuzzer (tests/fuzz/fuzz_inputs.h): NAME.v3.hrm, the file as the writer wrote it
(format version 3, with its plan section); NAME.v1.hrm, the same container as version 1 (bytes
8..15 = 1, 0: the header unprotected, so mutations reach its meaning; a version-1 reader ignores
the plan); NAME.json-data, the JSON header, a NUL, the data section (the harness frames it as
the current version with fresh checksums, so mutations reach the plan reader). The NAME.v2.hrm
seeds were written by the version-2 writer and are kept as they are.
"""
import json
import os
import struct
import subprocess
import sys
import tempfile

MODELS = {
    "fcnn_3fingers": (3, {"model": {"type": "fcnn", "hidden": [4], "between": ["batchnorm"], "dropout": 0.0}}),
    "fcnn_pca_output_3fingers": (3, {"model": {"type": "fcnn", "hidden": [4], "between": ["batchnorm"], "dropout": 0.0},
                                     "synergy": {"mode": "pca-output", "components": 5}}),
    "transformer_5fingers": (5, {"model": {"type": "transformer", "d_model": 8, "heads": 2, "layers": 1, "ff": 8,
                                           "embed_hidden": 4, "head_hidden": 4, "dropout": 0.1}}),
    "transformer_context3_3fingers": (3, {"model": {"type": "transformer", "d_model": 8, "heads": 2, "layers": 1,
                                                    "ff": 8, "embed_hidden": 4, "head_hidden": 4, "dropout": 0.1},
                                          "data": {"context": 3}}),
}


def main():
    train = os.path.abspath(sys.argv[1])
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "model_file")
    with tempfile.TemporaryDirectory() as tmp:
        for fingers, seed in ((3, 4), (5, 3)):
            subprocess.run([train, "synth", "--fingers", str(fingers), "--rows", "300", "--seed", str(seed),
                            "--out", f"s{fingers}.csv"], cwd=tmp, check=True, stdout=subprocess.DEVNULL)
        for name, (fingers, cfg) in MODELS.items():
            cfg = dict(cfg, training={"epochs": 1, "seed": 1})
            with open(os.path.join(tmp, "c.json"), "w") as f:
                json.dump(cfg, f)
            subprocess.run([train, "--config", "c.json", "--data", f"s{fingers}.csv", "--out", "m.hrm", "--quiet"],
                           cwd=tmp, check=True, stdout=subprocess.DEVNULL)
            with open(os.path.join(tmp, "m.hrm"), "rb") as f:
                v3 = f.read()
            assert v3[:8] == b"HRTMODEL" and struct.unpack_from("<I", v3, 8)[0] == 3
            header_len = struct.unpack_from("<Q", v3, 16)[0]
            header, data = v3[24:24 + header_len], v3[24 + header_len:]
            with open(os.path.join(out, name + ".v3.hrm"), "wb") as f:
                f.write(v3)
            with open(os.path.join(out, name + ".v1.hrm"), "wb") as f:
                f.write(v3[:8] + struct.pack("<II", 1, 0) + v3[16:])
            with open(os.path.join(out, name + ".json-data"), "wb") as f:
                f.write(header + b"\0" + data)


if __name__ == "__main__":
    main()
