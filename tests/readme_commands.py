#!/usr/bin/env python3
"""The commands of README.md, in order, for tests/test_readme.sh.

Every fenced block tagged ```sh is a list of commands, one a line (a trailing
"  # comment" is dropped); blocks tagged ```text are not commands, and an
untagged block is an error (each block must say which it is). A command with
a placeholder (FILE, DIR, N, K, P.problem, [options], "...") must have a
concrete twin. An HTML comment right after a block tells how to run it:

    <!-- readme-test
    netns                     run the block in a private network namespace (LCM stays in it)
    daemon                    ... with build/bin/uwmpd running in it (implies netns)
    twin: COMMAND => CONCRETE run CONCRETE in COMMAND's place
    not-run: COMMAND -- WHY   do not run COMMAND (e.g. `make test`: this test runs inside it)
    -->

Prints one JSON object a line: {"line": N, "cmd": ..., "netns": bool, "daemon": bool}
or {"line": N, "not_run": ..., "why": ...}; exits 2 naming README:LINE on a
block or command it cannot place.
"""
import json
import re
import sys

PLACEHOLDER = re.compile(r"(\bFILE\b|\bDIR\b|(?<![-\w])[NK](?![-\w])|\bP\.problem\b|\.\.\.|\[--|\bPATH\b)")


def strip_comment(line):
    """Drop a trailing comment: " # ..." (the README puts no "#" inside a command)."""
    m = re.search(r"\s+#(\s|$)", line)
    return (line[:m.start()] if m else line).rstrip()


def main(path):
    lines = open(path, encoding="utf-8").read().split("\n")
    out, i, bad = [], 0, []
    while i < len(lines):
        m = re.match(r"^```(\S*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        tag, start = m.group(1), i + 1
        j = start
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        body = list(enumerate(lines[start:j], start + 1))
        i = j + 1
        if tag == "text":
            continue
        if tag not in ("sh", "bash"):
            bad.append(f"{path}:{start}: code block without ```sh or ```text")
            continue
        # The readme-test comment after the block.
        opts, twins, not_run = set(), {}, {}
        k = i
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k < len(lines) and lines[k].strip().startswith("<!-- readme-test"):
            k += 1
            while k < len(lines) and "-->" not in lines[k]:
                d = lines[k].strip()
                if d in ("netns", "daemon"):
                    opts.add(d)
                elif d.startswith("twin:") and "=>" in d:
                    a, b = d[5:].split("=>", 1)
                    twins[a.strip()] = b.strip()
                elif d.startswith("not-run:") and " -- " in d:
                    a, b = d[8:].split(" -- ", 1)
                    not_run[a.strip()] = b.strip()
                elif d:
                    bad.append(f"{path}:{k + 1}: unknown readme-test directive '{d}'")
                k += 1
        for n, raw in body:
            cmd = strip_comment(raw)
            if not cmd:
                continue
            if cmd in not_run:
                out.append({"line": n, "not_run": cmd, "why": not_run.pop(cmd)})
                continue
            if cmd in twins:
                cmd = twins.pop(cmd)
            elif PLACEHOLDER.search(cmd):
                bad.append(f"{path}:{n}: '{cmd}' has a placeholder and no concrete twin")
                continue
            out.append({"line": n, "cmd": cmd, "netns": bool(opts), "daemon": "daemon" in opts})
        for a in list(twins) + list(not_run):
            bad.append(f"{path}:{start}: readme-test names '{a}', which is not a command of the block")
    if bad:
        print("\n".join(bad), file=sys.stderr)
        return 2
    for o in out:
        print(json.dumps(o))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "README.md"))
