#!/usr/bin/env python3
"""plot.docs: the h5py examples of docs/output.md run on the tubule's file.

usage: test_docs.py docs/output.md DATADIR WORKDIR

Every ```python block of docs/output.md that opens "tubule.h5" is run (in
WORKDIR, with the tubule's file copied there) and must exit 0 and print
something.
"""
import os
import re
import shutil
import subprocess
import sys

doc, data, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
shutil.copy(os.path.join(data, "tubule.h5"), os.path.join(work, "tubule.h5"))
blocks = re.findall(r"```python\n(.*?)```", open(doc).read(), re.S)
blocks = [b for b in blocks if '"tubule.h5"' in b]
if len(blocks) < 2:
    sys.exit(f"plot.docs: expected the h5py examples in {doc}, found {len(blocks)}")
fails = 0
for k, b in enumerate(blocks):
    r = subprocess.run([sys.executable, "-c", b], cwd=work, capture_output=True, text=True)
    print(f"--- example {k + 1}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    if r.returncode != 0 or not r.stdout.strip():
        fails += 1
sys.exit(1 if fails else 0)
