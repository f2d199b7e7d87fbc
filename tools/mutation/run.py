#!/usr/bin/env python3
"""Mutation testing of the C sources (issue 17 part 5): `make mutation`.

universalmutator (C mode: universal.rules + c.rules + c_like.rules) makes the
mutants of src/core, src/lcm and src/io; each one is applied to a plain copy
of the tree, built with the project's flags, and the cmocka test programs are
run against it. docs/testing.md ("Mutation testing") explains the classes,
the score and the knobs; this file is the implementation.

Runs under build/venv (the Makefile's `mutation` target builds it from
tools/requirements.txt, where universalmutator is pinned).
"""
import argparse
import contextlib
import io
import json
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tarfile
import threading
import time

try:
    from universalmutator import mutator as um
    import universalmutator as um_pkg
except ImportError:  # pragma: no cover - the Makefile installs it
    sys.exit("mutation: universalmutator is not installed in this Python "
             "(run `make venv`; it is pinned in tools/requirements.txt)")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RULES = ["universal.rules", "c.rules", "c_like.rules"]   # what `mutate x.c c` uses
SOURCE_DIRS = ("src/core", "src/lcm", "src/io")
OPT = "-O2"   # the project's -O2 without -g: same code, smaller and faster links,
              # and byte-identical objects for mutants that compile to the same code
WARN_NO_ERROR = "-Wall -Wextra -Wpedantic"
# Warnings for what ISO C forbids (-Wpedantic: a zero-size array, ...) or that
# GCC 14 makes errors by default (constraint violations): a mutant that only
# compiles with them is not valid C, not a build kill.
INVALID_WARNINGS = ("implicit-function-declaration", "implicit-int", "int-conversion",
                    "incompatible-pointer-types", "-Wpedantic")
TARGET_HIGH = {"src/core/" + f for f in ("collide.c", "posture.c", "path.c", "planner.c", "chain.c")}
LCM_TESTS = ("test_lcm_bridge", "test_lcm_e2e")
EXCLUDED_TESTS = ("test_faults_daemon", "test_lcm_daemon")   # the daemon fault and pressure tests (issues 9, 14): not per mutant
MIN_TIMEOUT_S = 5.0
MAKE_ENV_DROP = ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES", "GNUMAKEFLAGS")


def log(msg):
    print(msg, flush=True)


def make_env():
    env = dict(os.environ)
    for k in MAKE_ENV_DROP:
        env.pop(k, None)
    return env


def target_of(path):
    if path in TARGET_HIGH:
        return 0.90
    if path.startswith("src/core/"):
        return 0.80
    return None


# ---- the tree: snapshot, base build, worker copies ----------------------------------

def tracked_files(rev):
    """{relpath: bytes} of the tracked files: of commit `rev`, or of the work tree."""
    files = {}
    if rev:
        tar = subprocess.run(["git", "-C", ROOT, "archive", "--format=tar", rev],
                             check=True, capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(tar)) as t:
            for m in t.getmembers():
                if m.isfile():
                    files[m.name] = t.extractfile(m).read()
    else:
        out = subprocess.run(["git", "-C", ROOT, "ls-files", "-z"], check=True,
                             capture_output=True).stdout.decode()
        for rel in out.split("\0"):
            p = os.path.join(ROOT, rel)
            if rel and os.path.isfile(p):
                with open(p, "rb") as f:
                    files[rel] = f.read()
    return files


def snapshot_into(base, files):
    """Make `base` hold exactly `files` outside base/build/, rewriting only the
    files whose bytes differ (so an unchanged tree needs no rebuild)."""
    os.makedirs(base, exist_ok=True)
    for rel, data in files.items():
        p = os.path.join(base, rel)
        try:
            with open(p, "rb") as f:
                if f.read() == data:
                    continue
        except OSError:
            pass
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, "wb") as f:
            f.write(data)
        if os.access(os.path.join(ROOT, rel), os.X_OK) or rel.endswith(".sh") or rel == ".ci/run":
            os.chmod(p, 0o755)
    for dirpath, dirnames, filenames in os.walk(base):
        rel_dir = os.path.relpath(dirpath, base)
        if rel_dir == "build" or rel_dir.startswith("build" + os.sep):
            dirnames[:] = []
            continue
        if rel_dir == ".":
            dirnames[:] = [d for d in dirnames if d != "build"]
        for fn in filenames:
            rel = os.path.normpath(os.path.join(rel_dir, fn))
            if rel not in files:
                os.remove(os.path.join(dirpath, fn))


def manifest(top):
    """{relpath: (kind, size, mtime_ns)} of everything under top."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(top):
        rel_dir = os.path.relpath(dirpath, top)
        for d in dirnames:
            p = os.path.join(dirpath, d)
            if os.path.islink(p):
                out[os.path.normpath(os.path.join(rel_dir, d))] = ("l", 0, 0)
            else:
                out[os.path.normpath(os.path.join(rel_dir, d))] = ("d", 0, 0)
        for fn in filenames:
            p = os.path.join(dirpath, fn)
            st = os.lstat(p)
            kind = "l" if os.path.islink(p) else "f"
            out[os.path.normpath(os.path.join(rel_dir, fn))] = (kind, st.st_size, st.st_mtime_ns)
    return out


def mirror(base, base_manifest, work):
    """Make work an exact copy of base (contents and mtimes), copying only what differs."""
    if not os.path.isdir(work):
        shutil.copytree(base, work, symlinks=True)
        return
    have = manifest(work)
    for rel in sorted(set(have) - set(base_manifest), key=len, reverse=True):
        p = os.path.join(work, rel)
        if have[rel][0] == "d":
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.remove(p)
    for rel in sorted(base_manifest, key=len):
        kind, size, mtime = base_manifest[rel]
        src, dst = os.path.join(base, rel), os.path.join(work, rel)
        if kind == "d":
            os.makedirs(dst, exist_ok=True)
        elif have.get(rel) != base_manifest[rel]:
            if os.path.lexists(dst) and (os.path.isdir(dst) and not os.path.islink(dst)):
                shutil.rmtree(dst)
            elif os.path.lexists(dst):
                os.remove(dst)
            if kind == "l":
                os.symlink(os.readlink(src), dst)
            else:
                shutil.copy2(src, dst)
                os.utime(dst, ns=(mtime, mtime))


def run_make(cwd, targets, jobs=1, warn=None, quiet=True):
    cmd = ["make", "--no-print-directory", "-j%d" % jobs, "OPT=" + OPT]
    if warn is not None:
        cmd.append("WARN=" + warn)
    p = subprocess.run(cmd + list(targets), cwd=cwd, env=make_env(),
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
    return p.returncode, p.stdout


# ---- mutants --------------------------------------------------------------------------

_PUNCT = r">>=|<<=|\.\.\.|->|\+\+|--|<<|>>|<=|>=|==|!=|&&|\|\||[-+*/%&|^!=<>]=|##"
_TOKEN = re.compile(r'"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])*\'|[A-Za-z_0-9.]+|' + _PUNCT + r"|\S")


def code_tokens(text):
    """C tokens of text with comments removed; None if a /* is left open
    (the mutant then comments out code below it)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
            out.append(" ")
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            if j < 0:
                return None
            i = j + 2
            out.append(" ")
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(text[i:j + 1])
            i = j + 1
        else:
            out.append(c)
            i += 1
    return _TOKEN.findall("".join(out))


def norm_text(text):
    """A mutated line as the equivalent list writes it: trimmed, inner runs of
    blanks as one space, an inserted line break as a literal \\n."""
    return "\\n".join(" ".join(part.split()) for part in text.rstrip("\n").split("\n"))


def generate(base, path):
    """universalmutator's mutants of one file, less those that change comments
    or blanks only. Returns (mutants, comment_only_count)."""
    with open(os.path.join(base, path), encoding="utf-8", errors="replace") as f:
        source = f.readlines()
    with contextlib.redirect_stdout(io.StringIO()):
        raw = um.mutants_regexp(source, ruleFiles=RULES, ignorePatterns=[], ignoreStringOnly=True)
    mutants, comment_only = [], 0
    per_line = {}
    for (lineno, new, rule, _pair) in raw:
        old = source[lineno - 1]
        a, b = code_tokens(old), code_tokens(new)
        if a is not None and a == b:
            comment_only += 1
            continue
        k = per_line.get(lineno, 0)
        per_line[lineno] = k + 1
        mutants.append({
            "id": "%s:%d:%d" % (path, lineno, k),
            "file": path, "line": lineno,
            "old": old.rstrip("\n"), "new": new.rstrip("\n"),
            "rule": rule[1],
        })
    return mutants, comment_only


def load_equivalent(path):
    """tools/mutation/equivalent.txt: `FILE:LINE | MUTATED LINE | WHY` per line."""
    entries = []
    if not os.path.exists(path):
        return entries
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            s = line.rstrip("\n")
            if not s.strip() or s.lstrip().startswith("#"):
                continue
            parts = s.split(" | ")
            m = re.match(r"^\s*(\S+):(\d+)\s*$", parts[0])
            if len(parts) < 3 or not m or not parts[-1].strip():
                sys.exit("%s:%d: expected `FILE:LINE | MUTATED LINE | WHY`, got: %s" % (path, n, s))
            entries.append({"file": m.group(1), "line": int(m.group(2)),
                            "text": norm_text(" | ".join(parts[1:-1])),
                            "why": parts[-1].strip(), "where": "%s:%d" % (os.path.relpath(path, ROOT), n)})
    return entries


def match_equivalent(mutants, entries):
    """Attach each entry to its mutant: same file, line and mutated text; or,
    when the line moved, the one mutant of that file with that text."""
    by_key = {(m["file"], m["line"], norm_text(m["new"])): m for m in mutants}
    by_text = {}
    for m in mutants:
        by_text.setdefault((m["file"], norm_text(m["new"])), []).append(m)
    stale, moved = [], []
    for e in entries:
        m = by_key.get((e["file"], e["line"], e["text"]))
        if m is None:
            cands = by_text.get((e["file"], e["text"]), [])
            if len(cands) == 1:
                m = cands[0]
                moved.append({"entry": e, "now": m["line"]})
        if m is None:
            stale.append(e)
        else:
            m["equivalent"] = e["why"]
    return stale, moved


# ---- one mutant -----------------------------------------------------------------------

class Cancelled(Exception):
    pass


def _limits():
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
    resource.setrlimit(resource.RLIMIT_FSIZE, (256 << 20, 256 << 20))


def run_test(work, name, timeout, cancel, logpath):
    """Run build/tests/NAME from work; (status, seconds) with status 'pass',
    'fail:<rc>', 'signal:<sig>' or 'timeout'."""
    t0 = time.monotonic()
    with open(logpath, "wb") as out:
        p = subprocess.Popen([os.path.join("build", "tests", name)], cwd=work, stdin=subprocess.DEVNULL,
                             stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                             preexec_fn=_limits, env=make_env())
        status = None
        while True:
            try:
                rc = p.wait(timeout=0.2)
                break
            except subprocess.TimeoutExpired:
                if cancel.is_set() or time.monotonic() - t0 > timeout:
                    status = "cancelled" if cancel.is_set() else "timeout"
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
                    break
    with contextlib.suppress(ProcessLookupError):   # anything the test left behind (uwmpd)
        os.killpg(p.pid, signal.SIGKILL)
    dt = time.monotonic() - t0
    if status == "cancelled":
        raise Cancelled()
    if status is None:
        status = "pass" if rc == 0 else ("signal:%d" % -rc if rc < 0 else "fail:%d" % rc)
    return status, dt


def tail(path, n=12):
    try:
        with open(path, "rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 4096))
            return f.read().decode(errors="replace").splitlines()[-n:]
    except OSError:
        return []


def object_of(path):
    return os.path.join("build", "obj", os.path.splitext(path)[0] + ".o")


def tests_for(path, core_tests):
    return list(core_tests) + (list(LCM_TESTS) if path.startswith("src/lcm/") else [])


def same_file(a, b):
    try:
        if os.path.getsize(a) != os.path.getsize(b):
            return False
        with open(a, "rb") as fa, open(b, "rb") as fb:
            while True:
                x, y = fa.read(1 << 20), fb.read(1 << 20)
                if x != y:
                    return False
                if not x:
                    return True
    except OSError:
        return False


def run_mutant(m, work, ctx, order, cancel):
    """Apply m to work (already a mirror of base), build, test. Returns the result dict."""
    t0 = time.monotonic()
    base = ctx["base"]
    res = {"status": None}
    src = os.path.join(work, m["file"])
    with open(src, encoding="utf-8", errors="replace") as f:
        lines = f.readlines()
    lines[m["line"] - 1] = m["new"] + "\n"
    with open(src, "w", encoding="utf-8") as f:
        f.writelines(lines)
    # Newer than its object (the mirror keeps base's old times), never in the future.
    later = max(time.time_ns(), os.stat(os.path.join(work, object_of(m["file"]))).st_mtime_ns + 1000)
    os.utime(src, ns=(later, later))

    obj = object_of(m["file"])
    rc, out = run_make(work, [obj])
    if cancel.is_set():
        raise Cancelled()
    if rc != 0:
        rc2, out2 = run_make(work, [obj], warn=WARN_NO_ERROR)
        if rc2 == 0 and not any(w in out2 for w in INVALID_WARNINGS):
            res.update(status="killed", how="build", detail=[l for l in out.splitlines() if "error" in l][:3])
        else:
            res.update(status="invalid", how="compile", detail=[l for l in (out2 or out).splitlines() if "error" in l][:3])
        res["seconds"] = round(time.monotonic() - t0, 2)
        return res
    if same_file(os.path.join(work, obj), os.path.join(base, obj)):
        res.update(status="equivalent", how="same-code",
                   detail=["compiles to the same object code as the original (%s, no -g)" % OPT])
        res["seconds"] = round(time.monotonic() - t0, 2)
        return res
    ran = []
    for t in order:
        # Linked just before it runs: a mutant the first test kills costs one link.
        deps = [os.path.join("build", "tests", t)] + (["build/bin/uwmpd"] if t == "test_lcm_e2e" else [])
        rc, out = run_make(work, deps)
        if cancel.is_set():
            raise Cancelled()
        if rc != 0:
            res.update(status="invalid", how="link",
                       detail=[l for l in out.splitlines() if "error" in l or "undefined" in l][:3])
            res["seconds"] = round(time.monotonic() - t0, 2)
            return res
        if all(same_file(os.path.join(work, d), os.path.join(base, d)) for d in deps):
            continue   # the mutated object is not linked in: the clean run stands
        logpath = os.path.join(ctx["logs"], "%s.log" % os.path.basename(work))
        status, dt = run_test(work, t, ctx["timeouts"][t], cancel, logpath)
        ran.append([t, status, round(dt, 2)])
        if status != "pass":
            res.update(status="killed", how="timeout" if status == "timeout" else "test", test=t,
                       detail=["%s: %s after %.1f s" % (t, status, dt)] + tail(logpath, 6))
            break
    else:
        res.update(status="survived")
    res["ran"] = ran
    res["seconds"] = round(time.monotonic() - t0, 2)
    return res


# ---- report -----------------------------------------------------------------------------

def pct(x):
    return "n/a" if x is None else "%.1f%%" % (100 * x)


def summarize(files, gen_counts, results):
    rows = {}
    for path in files:
        rows[path] = {"rules": gen_counts[path]["mutants"], "comment_only": gen_counts[path]["comment_only"],
                      "run": 0, "invalid": 0, "generated": 0, "equivalent": 0, "equivalent_listed": 0,
                      "equivalent_same_code": 0, "killed": 0, "killed_test": 0, "killed_timeout": 0,
                      "killed_build": 0, "survived": 0}
    for m, r in results:
        row = rows[m["file"]]
        row["run"] += 1
        s = r["status"]
        if s == "invalid":
            row["invalid"] += 1
            continue
        row["generated"] += 1
        if s == "equivalent":
            row["equivalent"] += 1
            row["equivalent_listed" if r["how"] == "listed" else "equivalent_same_code"] += 1
        elif s == "killed":
            row["killed"] += 1
            row["killed_" + r["how"]] += 1
        elif s == "survived":
            row["survived"] += 1
    for path, row in rows.items():
        d = row["generated"] - row["equivalent"]
        row["score"] = row["killed"] / d if d > 0 else None
        row["target"] = target_of(path)
        row["meets_target"] = None if row["target"] is None or row["score"] is None else row["score"] >= row["target"]
    return rows


def write_report(out, cfg, files, gen_counts, results, stale, moved, elapsed, partial):
    rows = summarize(files, gen_counts, results)
    counts = ("rules", "comment_only", "run", "invalid", "generated", "equivalent", "equivalent_listed",
              "equivalent_same_code", "killed", "killed_test", "killed_timeout", "killed_build", "survived")
    tot = {k: sum(r[k] for r in rows.values()) for k in counts}
    d = tot["generated"] - tot["equivalent"]
    tot["score"] = tot["killed"] / d if d > 0 else None
    survivors = [(m, r) for m, r in results if r["status"] == "survived"]
    doc = {
        "config": cfg, "elapsed_s": round(elapsed, 1), "partial": partial,
        "files": rows, "total": tot,
        "stale_equivalent_entries": stale,
        "moved_equivalent_entries": [{"where": x["entry"]["where"], "file": x["entry"]["file"],
                                      "listed_line": x["entry"]["line"], "now": x["now"]} for x in moved],
        "mutants": [dict(m, **r) for m, r in results],
    }
    with open(os.path.join(out, "report.json"), "w") as f:
        json.dump(doc, f, indent=1)
    L = []
    L.append("# Mutation testing report%s" % (" (PARTIAL: interrupted)" if partial else ""))
    L.append("")
    L.append("universalmutator %s, C rules (%s); %s; seed %s; %d workers; %s; %.0f s." % (
        cfg["universalmutator"], ", ".join(RULES),
        "sample of %d compilable mutants" % cfg["sample"] if cfg["sample"] else "every mutant",
        cfg["seed"], cfg["jobs"], "tree: " + (cfg["rev"] or "work tree (tracked files)"), elapsed))
    L.append("Tests per mutant: %s; for src/lcm also %s. Timeout per program: %g x its clean time, at least %g s (counts as killed)." % (
        " ".join(cfg["core_tests"]), " ".join(LCM_TESTS), cfg["timeout_factor"], MIN_TIMEOUT_S))
    L.append("")
    L.append("score = killed / (generated - equivalent); generated = mutants that compile (universalmutator's"
             " valid mutants); killed = a test failed or timed out, or the -Werror build refused a valid mutant;"
             " equivalent = listed in tools/mutation/equivalent.txt or compiled to the same object code.")
    L.append("")
    L.append("| file | mutants | run | invalid | generated | equivalent | killed (test/timeout/build) | survived | score | target |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for path in files:
        r = rows[path]
        tgt = "—" if r["target"] is None else ">= %d%%%s" % (round(100 * r["target"]),
              "" if r["meets_target"] is None else (" ok" if r["meets_target"] else " **below**"))
        L.append("| %s | %d | %d | %d | %d | %d (%d+%d) | %d (%d/%d/%d) | %d | %s | %s |" % (
            path, r["rules"], r["run"], r["invalid"], r["generated"], r["equivalent"], r["equivalent_listed"],
            r["equivalent_same_code"], r["killed"], r["killed_test"], r["killed_timeout"], r["killed_build"],
            r["survived"], pct(r["score"]), tgt))
    L.append("| **total** | %d | %d | %d | %d | %d (%d+%d) | %d (%d/%d/%d) | %d | %s | |" % (
        tot["rules"], tot["run"], tot["invalid"], tot["generated"], tot["equivalent"], tot["equivalent_listed"],
        tot["equivalent_same_code"], tot["killed"], tot["killed_test"], tot["killed_timeout"], tot["killed_build"],
        tot["survived"], pct(tot["score"])))
    L.append("")
    L.append("mutants = universalmutator's mutants of the file (less %d that touch comments or blanks only); "
             "run = those tried here; invalid = did not compile or link (not C), left out of the score; "
             "equivalent = listed + same object code. A score over a few mutants is indicative only." % tot["comment_only"])
    L.append("")
    L.append("## Survivors (%d)" % len(survivors))
    L.append("")
    if survivors:
        L.append("Each: a change no test noticed. Either a test gap, or an equivalent mutant to add to"
                 " tools/mutation/equivalent.txt with the reason.")
        L.append("")
        L.append("```diff")
        for m, r in sorted(survivors, key=lambda x: (x[0]["file"], x[0]["line"])):
            L.append("@@ %s:%d @@" % (m["file"], m["line"]))
            L.append("-" + m["old"])
            for part in m["new"].split("\n"):
                L.append("+" + part)
        L.append("```")
    else:
        L.append("None.")
    L.append("")
    eq = [(m, r) for m, r in results if r["status"] == "equivalent"]
    if eq:
        L.append("## Equivalent (%d)" % len(eq))
        L.append("")
        for m, r in sorted(eq, key=lambda x: (x[0]["file"], x[0]["line"])):
            L.append("- %s:%d `%s` — %s" % (m["file"], m["line"], norm_text(m["new"]),
                                           m.get("equivalent") or r["detail"][0]))
        L.append("")
    if stale or moved:
        L.append("## tools/mutation/equivalent.txt to update")
        L.append("")
        for e in stale:
            L.append("- %s: %s:%d `%s` matches no mutant of the tree (source changed?)" % (e["where"], e["file"], e["line"], e["text"]))
        for x in moved:
            e = x["entry"]
            L.append("- %s: %s:%d is now line %d" % (e["where"], e["file"], e["line"], x["now"]))
        L.append("")
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(L))
    return rows, tot


# ---- main ---------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--files", default=os.environ.get("MUTATION_FILES", ""),
                    help="C files to mutate (default: every .c of src/core, src/lcm, src/io)")
    ap.add_argument("--sample", type=int, default=int(os.environ.get("MUTATION_SAMPLE") or 0),
                    help="a seeded sample of N compilable mutants (0: all)")
    ap.add_argument("--seed", type=int, default=int(os.environ.get("MUTATION_SEED") or 1))
    ap.add_argument("--jobs", type=int, default=int(os.environ.get("MUTATION_JOBS") or os.cpu_count() or 2))
    ap.add_argument("--rev", default=os.environ.get("MUTATION_REV", ""),
                    help="mutate this commit (git archive) instead of the work tree's tracked files")
    ap.add_argument("--timeout-factor", type=float, default=float(os.environ.get("MUTATION_TIMEOUT_FACTOR") or 3))
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "mutation"))
    ap.add_argument("--equivalent", default=os.path.join(ROOT, "tools", "mutation", "equivalent.txt"))
    ap.add_argument("--list", action="store_true", help="list the mutants (after sampling order) and stop")
    a = ap.parse_args()
    t_start = time.monotonic()
    out = os.path.abspath(a.out)
    base = os.path.join(out, "base")
    logs = os.path.join(out, "logs")
    os.makedirs(logs, exist_ok=True)
    jobs = max(1, a.jobs)

    log("mutation: snapshot of %s -> %s" % (a.rev or "the work tree's tracked files", os.path.relpath(base, ROOT)))
    files_in_tree = tracked_files(a.rev)
    snapshot_into(base, files_in_tree)
    all_c = sorted(p for p in files_in_tree if p.endswith(".c") and os.path.dirname(p) in SOURCE_DIRS)
    if a.files.split():
        files = []
        for p in a.files.split():
            p = os.path.normpath(p)
            if p not in all_c:
                sys.exit("mutation: %s is not a tracked .c file of %s" % (p, ", ".join(SOURCE_DIRS)))
            files.append(p)
    else:
        files = all_c

    core_tests = sorted(os.path.splitext(os.path.basename(p))[0] for p in files_in_tree
                        if re.match(r"^tests/test_\w+\.c$", p))
    core_tests = [t for t in core_tests if t not in LCM_TESTS and t not in EXCLUDED_TESTS]
    any_lcm = any(p.startswith("src/lcm/") for p in files)
    all_tests = core_tests + (list(LCM_TESTS) if any_lcm else [])

    # Mutants.
    mutants, gen_counts = [], {}
    for p in files:
        ms, comment_only = generate(base, p)
        gen_counts[p] = {"mutants": len(ms), "comment_only": comment_only}
        mutants += ms
    entries = load_equivalent(a.equivalent)
    stale, moved = match_equivalent(mutants, [e for e in entries if e["file"] in files])
    order = list(mutants)
    if a.sample:
        random.Random(a.seed).shuffle(order)
    log("mutation: %d mutants of %d files (%d comment/blank-only left out); %s" % (
        len(mutants), len(files), sum(c["comment_only"] for c in gen_counts.values()),
        "sample of %d compilable ones, seed %d" % (a.sample, a.seed) if a.sample else "all of them"))
    if a.list:
        for m in order:
            print("%s\t%s\t%s" % (m["id"], norm_text(m["new"]), m.get("equivalent", "")))
        return 0

    # Base build, workers, clean run.
    bins = ["build/tests/" + t for t in all_tests] + ["build/bin/uwmpd"]
    t0 = time.monotonic()
    rc, outp = run_make(base, bins, jobs=jobs)
    if rc != 0:
        sys.stderr.write(outp[-4000:])
        sys.exit("mutation: the unmutated tree does not build (%s)" % os.path.relpath(base, ROOT))
    log("mutation: base built in %.0f s" % (time.monotonic() - t0))
    base_manifest = manifest(base)
    works = [os.path.join(out, "work-%d" % (i + 1)) for i in range(jobs)]
    for w in works:
        mirror(base, base_manifest, w)
    for stray in os.listdir(out):
        if re.match(r"^work-\d+$", stray) and os.path.join(out, stray) not in works:
            shutil.rmtree(os.path.join(out, stray), ignore_errors=True)

    clean = {}
    never = threading.Event()
    lock = threading.Lock()
    pending = list(all_tests)
    failures = []

    def clean_worker(w):
        while True:
            with lock:
                if not pending:
                    return
                t = pending.pop(0)
            status, dt = run_test(w, t, 600, never, os.path.join(logs, "clean-%s.log" % t))
            with lock:
                clean[t] = dt
                if status != "pass":
                    failures.append((t, status))
    t0 = time.monotonic()
    th = [threading.Thread(target=clean_worker, args=(w,)) for w in works]
    [x.start() for x in th]
    [x.join() for x in th]
    if failures:
        for t, s in failures:
            log("mutation: clean run: %s %s (log %s)" % (t, s, os.path.relpath(os.path.join(logs, "clean-%s.log" % t), ROOT)))
        sys.exit("mutation: the unmutated tree fails its tests; mutation testing needs a green baseline")
    timeouts = {t: max(a.timeout_factor * clean[t], MIN_TIMEOUT_S) for t in all_tests}
    log("mutation: clean run %.0f s (%s)" % (time.monotonic() - t0, ", ".join("%s %.1fs" % (t, clean[t]) for t in all_tests)))

    ctx = {"base": base, "logs": logs, "timeouts": timeouts}
    kills = {}   # (file, test) -> kills so far: the likeliest killer runs first

    def test_order(path):
        ts = tests_for(path, core_tests)
        stem = "test_" + os.path.splitext(os.path.basename(path))[0]
        return sorted(ts, key=lambda t: (-(kills.get((path, t), 0) + (3 if t == stem else 0)), clean[t]))

    results = {}        # position in order -> result
    cutoff = [None]     # last position kept, when sampling
    free = list(works)
    inflight = {}       # pos -> (thread, cancel event)
    cond = threading.Condition()
    done_count = [0]

    def valid(r):
        return r["status"] != "invalid"

    def prefix_cut():
        if not a.sample:
            return None
        n = 0
        for pos in range(len(order)):
            if pos not in results:
                return None
            if valid(results[pos]):
                n += 1
                if n == a.sample:
                    return pos
        return len(order) - 1

    def show(pos, m, r):
        done_count[0] += 1
        what = r["status"]
        if r.get("how") == "test":
            what += ": " + r["test"]
        elif r.get("how") == "timeout":
            what += ": timeout " + r["test"]
        elif r.get("how"):
            what += ": " + {"build": "-Werror build", "compile": "does not compile",
                            "link": "does not link"}.get(r["how"], r["how"])
        log("[%d] %-32s %s:%d  %s  -> %s" % (done_count[0], what, m["file"], m["line"], norm_text(m["new"])[:70],
                                             "%.1fs" % r.get("seconds", 0)))

    def job(pos, m, w, cancel):
        r = None
        try:
            mirror(base, base_manifest, w)
            r = run_mutant(m, w, ctx, test_order(m["file"]), cancel)
        except Cancelled:
            r = None
        except Exception as e:  # an infrastructure fault: say so, count it as nothing
            r = {"status": "error", "detail": [repr(e)]}
        with cond:
            inflight.pop(pos, None)
            free.append(w)
            if r is not None and r["status"] != "error":
                results[pos] = r
                if r["status"] == "killed" and r.get("test"):
                    kills[(m["file"], r["test"])] = kills.get((m["file"], r["test"]), 0) + 1
                show(pos, m, r)
            elif r is not None:
                log("mutation: worker error on %s: %s" % (m["id"], r["detail"][0]))
                errors.append(m["id"])
            cond.notify_all()

    errors = []
    partial = False
    nxt = 0
    try:
        with cond:
            while True:
                cut = prefix_cut()
                if cut is not None:
                    cutoff[0] = cut
                    for pos, (_t, ev) in list(inflight.items()):
                        if pos > cut:
                            ev.set()
                if cutoff[0] is None:
                    while free and nxt < len(order):
                        m = order[nxt]
                        if m.get("equivalent"):
                            results[nxt] = {"status": "equivalent", "how": "listed", "detail": [m["equivalent"]]}
                            show(nxt, m, results[nxt])
                            nxt += 1
                            continue
                        w = free.pop(0)
                        ev = threading.Event()
                        t = threading.Thread(target=job, args=(nxt, m, w, ev), daemon=True)
                        inflight[nxt] = (t, ev)
                        t.start()
                        nxt += 1
                if not inflight and (cutoff[0] is not None or nxt >= len(order)):
                    break
                cond.wait(timeout=1.0)
    except KeyboardInterrupt:
        partial = True
        log("mutation: interrupted; writing the partial report")
        with cond:
            for _pos, (_t, ev) in inflight.items():
                ev.set()
        for _pos, (t, _ev) in list(inflight.items()):
            t.join(timeout=30)

    last = cutoff[0] if cutoff[0] is not None else len(order) - 1
    kept = [(order[p], results[p]) for p in sorted(results) if p <= last]
    kept.sort(key=lambda x: (files.index(x[0]["file"]), x[0]["line"], x[0]["id"]))
    if a.sample and cutoff[0] is None and not partial:
        log("mutation: only %d compilable mutants exist; all were run" % sum(1 for _m, r in kept if valid(r)))
    cfg = {"universalmutator": getattr(um_pkg, "__version__", None) or _um_version(), "rules": RULES,
           "files": files, "sample": a.sample, "seed": a.seed, "jobs": jobs, "rev": a.rev,
           "opt": OPT, "timeout_factor": a.timeout_factor, "min_timeout_s": MIN_TIMEOUT_S,
           "core_tests": core_tests, "lcm_tests": list(LCM_TESTS),
           "clean_seconds": {t: round(clean[t], 2) for t in all_tests},
           "timeouts_s": {t: round(timeouts[t], 1) for t in all_tests}, "errors": errors}
    rows, tot = write_report(out, cfg, files, gen_counts, kept, stale, moved, time.monotonic() - t_start, partial)
    log("")
    log("%-28s %5s %7s %7s %6s %6s %8s  %s" % ("file", "gen", "equiv", "killed", "surv", "inval", "score", "target"))
    for p in files:
        r = rows[p]
        if r["run"] == 0:
            continue
        tgt = "" if r["target"] is None else ">= %d%%%s" % (round(100 * r["target"]),
              "" if r["meets_target"] is None else (" ok" if r["meets_target"] else " below"))
        log("%-28s %5d %7d %7d %6d %6d %8s  %s" % (p, r["generated"], r["equivalent"], r["killed"], r["survived"],
                                                    r["invalid"], pct(r["score"]), tgt))
    log("%-28s %5d %7d %7d %6d %6d %8s" % ("total", tot["generated"], tot["equivalent"], tot["killed"],
                                           tot["survived"], tot["invalid"], pct(tot["score"])))
    log("mutation: report in %s and report.json (%.0f s)" % (os.path.relpath(os.path.join(out, "report.md"), ROOT),
                                                          time.monotonic() - t_start))
    if errors:
        log("mutation: %d mutants hit a worker error (not counted): %s" % (len(errors), " ".join(errors[:10])))
        return 1
    return 130 if partial else 0


def _um_version():
    try:
        from importlib.metadata import version
        return version("universalmutator")
    except Exception:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
