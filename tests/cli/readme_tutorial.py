#!/usr/bin/env python3
"""The README's tutorial runs as written: its shell blocks, in order, in one shell in an empty directory,
with the program built here for `build/train/mograd` and each training cut to one epoch (the
README's budgets train for minutes). Every file the blocks name with --out or --plot must
exist afterwards.

    readme_tutorial.py README.md MOGRAD WORKDIR"""
import os
import re
import shutil
import subprocess
import sys


def tutorial_blocks(readme):
    text = open(readme, encoding="utf-8").read()
    start = text.index("## Tutorial")
    end = text.find("\n## ", start + 1)
    section = text[start:end if end >= 0 else len(text)]
    return re.findall(r"```sh\n(.*?)```", section, re.S)


def brief(block, mograd):
    block = block.replace("M=build/train/mograd", f"M={mograd}")
    block = re.sub(r"--minutes [0-9.]+", "--epochs 1", block)
    # The cleaner trains until validation stops improving: one epoch here.
    return re.sub(r"(train cleaner [^\n#]*?--out \S+)", r"\1 --epochs 1", block)


def main():
    readme, mograd, work = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
    blocks = tutorial_blocks(readme)
    assert len(blocks) >= 1, f"{readme}: no ```sh block under '## Tutorial'"
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    # One shell for all the blocks, as a reader types them in one terminal.
    script = "set -e\n" + "".join(brief(b, mograd) for b in blocks)
    outputs = [o for b in blocks for o in re.findall(r"--(?:out|plot) (\S+)", b)]
    run = subprocess.run(["bash", "-c", script], cwd=work, capture_output=True, text=True)
    assert run.returncode == 0, f"the tutorial failed ({run.returncode}):\n{script}\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}"
    missing = [o for o in outputs if not os.path.exists(os.path.join(work, o))]
    assert not missing, f"the tutorial did not write {missing}"
    print(f"{len(blocks)} blocks ran; {len(outputs)} outputs written")


if __name__ == "__main__":
    main()
