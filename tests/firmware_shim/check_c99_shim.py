#!/usr/bin/env python3
"""Build checks of the onboard shim: what its objects need from outside (nm -u), which headers
its code includes, and its call graph (worst-case stack, no recursion) from GCC's
-fcallgraph-info=su output.

  check_c99_shim.py symbols NM LIBRARY...
  check_c99_shim.py headers SOURCE_ROOT
  check_c99_shim.py stack CI_DIR ENTRY... [--limit BYTES] [--report FILE]
"""
import os
import re
import subprocess
import sys

# What freestanding C99 code on the Rabbit may call: <string.h> and <math.h>, the protocol
# library and the HAL. Sanitizer and PIC helpers appear in instrumented host builds only.
ALLOWED_LIBC = {
    "memcpy", "memmove", "memset", "memcmp",
    "sqrtf", "cosf", "sinf", "sincosf", "fabsf", "fmodf", "ceilf", "floorf", "acosf",
    "atan2f", "tanf",
}
# Sanitizer and fuzzer-coverage instrumentation (ASan, UBSan, SanitizerCoverage's sections).
ALLOWED_PREFIXES = ("hl_", "__asan_", "__ubsan_", "__sanitizer_", "__tsan_", "__sancov_",
                    "__start___sancov_", "__stop___sancov_")
ALLOWED_EXACT = {"_GLOBAL_OFFSET_TABLE_", "__stack_chk_fail", "__stack_chk_guard"}
FORBIDDEN = re.compile(
    r"^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|strdup|"
    r"_Zn[wa].*|_Zd[la].*|__cxa_.*|__gxx_personality.*|_Unwind_.*|"
    r"printf|fprintf|sprintf|snprintf|puts|putchar|abort|exit|assert|__assert_fail|"
    r"setjmp|longjmp|time|clock|rand|srand)$")

ALLOWED_SYSTEM_HEADERS = {"stdint.h", "stddef.h", "string.h", "math.h"}
# Host-only parts: the host HAL is not built for the vehicle.
HOST_ONLY = {"hoverlink/shim/host_hal.h"}
# Writable data the sanitizers and coverage instrumentation add (clang's UBSan source locations,
# ASan's global descriptors, SanitizerCoverage's switch tables): not the shim's own state. The
# normal build, which has none of them, checks the shim strictly.
INSTRUMENTATION_DATA_PREFIXES = ("__unnamed_", "__sancov_gen_", "___asan_gen_", "__asan_gen_")


def check_symbols(nm, libraries):
    bad = []
    seen = set()
    for lib in libraries:
        out = subprocess.run([nm, "-u", "--format=posix", lib], check=True, capture_output=True,
                             text=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) < 2 or parts[0].endswith(":") or parts[0].endswith("]:"):
                continue
            sym = parts[0]
            seen.add(sym)
            if FORBIDDEN.match(sym):
                bad.append(f"{lib}: forbidden {sym}")
            elif not (sym in ALLOWED_LIBC or sym in ALLOWED_EXACT or sym.startswith(ALLOWED_PREFIXES)):
                bad.append(f"{lib}: not on the freestanding list: {sym}")
        # all state lives in the hl_shim the caller owns: no writable globals or statics
        out = subprocess.run([nm, "--defined-only", "--format=posix", lib], check=True,
                             capture_output=True, text=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) >= 2 and parts[1] in ("B", "b", "D", "d", "C", "G", "g", "S", "s") \
                    and not parts[0].startswith(INSTRUMENTATION_DATA_PREFIXES):
                bad.append(f"{lib}: writable static data {parts[0]} ({parts[1]})")
    print("undefined symbols of the shim:", ", ".join(sorted(seen)))
    for b in bad:
        print("ERROR", b)
    return 1 if bad else 0


INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def check_headers(root):
    include_dirs = [os.path.join(root, "firmware_shim", "include"),
                    os.path.join(root, "protocol", "include")]
    start = []
    for d in ("firmware_shim/src",):
        for name in sorted(os.listdir(os.path.join(root, d))):
            if name.endswith(".c"):
                start.append(os.path.join(root, d, name))
    bad = []
    done = set()
    todo = list(start)
    while todo:
        path = todo.pop()
        if path in done:
            continue
        done.add(path)
        with open(path, encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                kind, name = m.groups()
                where = f"{os.path.relpath(path, root)}:{n}"
                if kind == "<":
                    if name not in ALLOWED_SYSTEM_HEADERS:
                        bad.append(f"{where}: <{name}> is not one of {sorted(ALLOWED_SYSTEM_HEADERS)}")
                    continue
                if name in HOST_ONLY:
                    bad.append(f"{where}: host-only header {name}")
                    continue
                found = [os.path.join(d, name) for d in include_dirs if os.path.isfile(os.path.join(d, name))]
                if not found:
                    bad.append(f'{where}: "{name}" is not in the shim or protocol include trees')
                    continue
                todo.append(found[0])
    print("files checked:", len(done))
    for f in sorted(os.path.relpath(p, root) for p in done):
        print("  ", f)
    for b in bad:
        print("ERROR", b)
    return 1 if bad else 0


NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
STACK = re.compile(r"(\d+) bytes \((static|dynamic|dynamic,bounded)\)")


def check_stack(ci_dir, entries, limit, report):
    funcs = {}   # (file, name) -> (bytes, qualifier)
    edges = {}   # (file, name) -> [target names]
    by_name = {}  # name -> [(file, name)] for defined functions
    external = set()
    for dirpath, _, names in os.walk(ci_dir):
        for fname in names:
            if not fname.endswith(".ci"):
                continue
            path = os.path.join(dirpath, fname)
            text = open(path, encoding="utf-8").read()
            for title, label in NODE.findall(text):
                m = STACK.search(label.replace("\\n", "\n"))
                if m:
                    key = (path, title)
                    funcs[key] = (int(m.group(1)), m.group(2))
                    by_name.setdefault(title, []).append(key)
            for src, dst in EDGE.findall(text):
                edges.setdefault((path, src), []).append(dst)

    def resolve(path, name):
        if (path, name) in funcs:
            return (path, name)  # a static function of the same file first
        cands = by_name.get(name, [])
        return cands[0] if cands else None

    bad = []
    # "dynamic,bounded" (outgoing-argument adjustments) still has the bound GCC reports
    dynamic = [f"{k[1]} ({v[1]})" for k, v in funcs.items() if v[1] == "dynamic"]
    if dynamic:
        bad.append("functions with unbounded stack frames: " + ", ".join(sorted(dynamic)))
    memo = {}
    onstack = []

    def depth(key):
        # iterative-safe for our small graphs; recursion here is in the checker, not the shim
        if key in memo:
            return memo[key]
        if key in onstack:
            cycle = " -> ".join(k[1] for k in onstack[onstack.index(key):] + [key])
            bad.append("recursion: " + cycle)
            return (0, [key[1]])
        onstack.append(key)
        best = (0, [])
        for dst in edges.get(key, []):
            target = resolve(key[0], dst)
            if target is None:
                external.add(dst)
                continue
            d = depth(target)
            if d[0] > best[0]:
                best = d
        onstack.pop()
        own = funcs[key][0]
        memo[key] = (own + best[0], [f"{key[1]} ({own} B)"] + best[1])
        return memo[key]

    lines = []
    worst = 0
    for entry in entries:
        key = by_name.get(entry, [None])[0]
        if key is None:
            bad.append(f"entry point {entry} not found in {ci_dir}")
            continue
        total, path = depth(key)
        worst = max(worst, total)
        lines.append(f"{entry}: worst-case stack {total} bytes: " + " -> ".join(path))
    for key in funcs:  # every function, so that a cycle anywhere is found
        depth(key)
    lines.append("functions analysed: %d; external calls (no stack counted): %s"
                 % (len(funcs), ", ".join(sorted(external))))
    for line in lines:
        print(line)
    if report:
        with open(report, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")
    if "__indirect_call" in external:
        bad.append("indirect calls (function pointers): the call graph would be incomplete")
    if limit and worst > limit:
        bad.append(f"worst-case stack {worst} bytes exceeds {limit}")
    for b in bad:
        print("ERROR", b)
    return 1 if bad else 0


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    cmd = argv[1]
    if cmd == "symbols":
        libs = [x for a in argv[3:] for x in a.split(";") if x]
        return check_symbols(argv[2], libs)
    if cmd == "headers":
        return check_headers(argv[2])
    if cmd == "stack":
        args = argv[2:]
        limit = 0
        report = None
        if "--limit" in args:
            i = args.index("--limit")
            limit = int(args[i + 1])
            del args[i:i + 2]
        if "--report" in args:
            i = args.index("--report")
            report = args[i + 1]
            del args[i:i + 2]
        return check_stack(args[0], args[1:], limit, report)
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
