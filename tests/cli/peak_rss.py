#!/usr/bin/env python3
"""Runs a command and fails when its peak RSS reaches a limit (issue 10, item 7; docs/reliability.md, "Scale").

Usage: peak_rss.py LIMIT_MIB COMMAND [ARG...]

The peak is the kernel's (wait4's ru_maxrss, what `/usr/bin/time -v` prints as "Maximum
resident set size" and /proc's VmHWM), for the command alone. Prints it; the command's own
output goes to this script's; a command that fails fails the script.
"""
import os
import subprocess
import sys
import time


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    limit_mib, cmd = float(sys.argv[1]), sys.argv[2:]
    start = time.monotonic()
    p = subprocess.Popen(cmd)
    _, status, usage = os.wait4(p.pid, 0)
    code = os.waitstatus_to_exitcode(status)
    peak_mib = usage.ru_maxrss / 1024
    print(f"peak RSS {peak_mib:.0f} MiB (limit {limit_mib:.0f} MiB), {time.monotonic() - start:.1f} s: {' '.join(cmd)}")
    if code != 0:
        sys.exit(f"FAIL: exit code {code}")
    if peak_mib >= limit_mib:
        sys.exit(f"FAIL: peak RSS {peak_mib:.0f} MiB, the limit is {limit_mib:.0f} MiB")


if __name__ == "__main__":
    main()
