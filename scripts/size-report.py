#!/usr/bin/env python3
"""Write build/<target>/size-report.txt: memory and stack figures of one target.

Called by `make TARGET=<t> test-c` (flight_sw/flight.mk). Sections:
  1. text/data/bss of the unit-test image and of each library (binutils `size`);
  2. the largest single stack frames (GCC -fstack-usage .su files);
  3. a call-graph stack bound (GCC -fcallgraph-info=su .ci files): the deepest
     path of frames from an entry point. It is a bound only for code compiled
     by this build; calls into the C library and through function pointers add
     an unknown amount and are listed;
  4. on bare metal, the stack high-water mark measured at run time (the startup
     code paints the stack and the exit code reads it back; see the log);
  5. a scan of the disassembly for fused multiply-add instructions, which would
     break bit-identity across targets. Finding one makes this script exit 1.
Standard library only (it runs before the virtual environment matters).
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

# Mnemonics of fused multiply-add on the four targets (x86 FMA3, A64, RV64 D,
# ARMv7 VFPv4/FPv5, and the vector forms).
FMA_MNEMONIC = re.compile(
    r"^(vfn?m(add|sub)\d*[sp][sd]|fn?madd|fn?msub|fml[as]|fn?madd\.[sd]|fn?msub\.[sd]"
    r"|vfn?m[as](\.f(32|64))?)$"
)
SU_LINE = re.compile(r"^(?P<loc>.*):(?P<func>[^:\s]+)\t(?P<bytes>\d+)\t(?P<kind>\S+)$")
CI_NODE = re.compile(r'^node: \{ title: "(?P<title>[^"]+)" label: "(?P<label>[^"]*)"')
CI_EDGE = re.compile(r'^edge: \{ sourcename: "(?P<src>[^"]+)" targetname: "(?P<dst>[^"]+)"')
CI_FRAME = re.compile(r"\\n(?P<bytes>\d+) bytes \((?P<kind>[^)]*)\)")
INDIRECT = "__indirect_call"


@dataclass
class CallGraph:
    """Functions defined in this build (frame size), and their call edges."""

    frame: dict[str, int] = field(default_factory=dict)
    kind: dict[str, str] = field(default_factory=dict)
    loc: dict[str, str] = field(default_factory=dict)
    edges: dict[str, set[str]] = field(default_factory=dict)
    by_name: dict[str, list[str]] = field(default_factory=dict)

    def resolve(self, title: str) -> list[str]:
        """A call target: the defined node itself, or defined functions of that name."""
        if title in self.frame:
            return [title]
        return self.by_name.get(title, [])


@dataclass
class Bound:
    bytes: int
    path: list[str]
    unknown: set[str]
    recursive: bool


def run(cmd: list[str]) -> str:
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def size_rows(size_tool: str, files: list[Path]) -> list[str]:
    """Berkeley `size` lines; libraries summed over their members (-t)."""
    rows = []
    for f in files:
        out = run([size_tool, "-t", str(f)]).splitlines() if f.suffix == ".a" else run([size_tool, str(f)]).splitlines()
        total = out[-1].split()
        rows.append(f"  {total[0]:>9} {total[1]:>9} {total[2]:>9}  {f}")
    return rows


def nm_symbols(nm: str, path: Path) -> dict[str, tuple[int, str]]:
    """Defined symbols with a size: name -> (bytes, nm type letter)."""
    table: dict[str, tuple[int, str]] = {}
    for line in run([nm, "-S", "--defined-only", str(path)]).splitlines():
        fields = line.split()
        if len(fields) == 4:
            table[fields[3]] = (int(fields[1], 16), fields[2])
    return table


def linked_share(nm: str, image: Path, libs: list[Path]) -> list[str]:
    """Bytes of the image (code+constants / data / bss) that come from each library."""
    symbols = nm_symbols(nm, image)
    rows = []
    claimed: set[str] = set()
    for lib in libs:
        names = set(nm_symbols(nm, lib)) - claimed
        claimed |= names
        sums = {"flash": 0, "data": 0, "bss": 0}
        for name in names & set(symbols):
            nbytes, kind = symbols[name]
            sums["bss" if kind in "bBsS" else "data" if kind in "dDgG" else "flash"] += nbytes
        rows.append(f"  {sums['flash']:>9} {sums['data']:>9} {sums['bss']:>9}  linked from {lib.name}")
    return rows


def largest_ram(nm: str, image: Path, count: int) -> list[str]:
    ram = [(n, name) for name, (n, kind) in nm_symbols(nm, image).items() if kind in "bBdDsSgG"]
    return [f"  {n:>9}  {name}" for n, name in sorted(ram, reverse=True)[:count]]


def read_su(files: list[Path]) -> list[tuple[int, str, str, str]]:
    frames = []
    for f in files:
        for line in f.read_text().splitlines():
            m = SU_LINE.match(line)
            if m:
                frames.append((int(m["bytes"]), m["func"], m["kind"], m["loc"]))
    return sorted(frames, reverse=True)


def read_ci(files: list[Path]) -> CallGraph:
    g = CallGraph()
    for f in files:
        for line in f.read_text().splitlines():
            n = CI_NODE.match(line)
            if n:
                fr = CI_FRAME.search(n["label"])
                if fr:  # a function defined in this translation unit
                    title = n["title"]
                    g.frame[title] = int(fr["bytes"])
                    g.kind[title] = fr["kind"]
                    g.loc[title] = n["label"].split("\\n")[1] if "\\n" in n["label"] else ""
                    name = title.rsplit(":", 1)[-1].split(".")[0]
                    g.by_name.setdefault(name, []).append(title)
                continue
            e = CI_EDGE.match(line)
            if e:
                g.edges.setdefault(e["src"], set()).add(e["dst"])
    return g


def stack_bound(g: CallGraph, root: str) -> Bound:
    """Deepest frame sum from root; iterative DFS (no recursion limit issues)."""
    memo: dict[str, Bound] = {}
    on_stack: set[str] = set()
    todo: list[tuple[str, bool]] = [(root, False)]
    while todo:
        node, expanded = todo.pop()
        if node in memo:
            continue
        callees = [c for t in sorted(g.edges.get(node, ())) for c in (g.resolve(t) or [t])]
        if not expanded:
            on_stack.add(node)
            todo.append((node, True))
            todo.extend((c, False) for c in callees if c in g.frame and c not in memo and c not in on_stack)
            continue
        on_stack.discard(node)
        best = Bound(0, [], set(), False)
        unknown: set[str] = set()
        recursive = False
        for c in callees:
            if c not in g.frame:
                unknown.add(c)
                continue
            sub = memo.get(c)
            if sub is None:  # c is an ancestor: a cycle
                recursive = True
                continue
            unknown |= sub.unknown
            recursive |= sub.recursive
            if sub.bytes > best.bytes:
                best = sub
        if g.kind.get(node, "static") != "static":
            unknown.add(f"{node} (frame {g.kind[node]})")
        memo[node] = Bound(g.frame[node] + best.bytes, [node] + best.path, unknown, recursive)
    return memo[root]


def fma_scan(objdump: str, files: list[Path]) -> list[str]:
    hits = []
    for f in files:
        func = "?"
        for line in run([objdump, "-d", "--no-show-raw-insn", str(f)]).splitlines():
            if line.endswith(">:"):
                func = line.split("<", 1)[-1][:-2]
                continue
            parts = line.split("\t")
            if len(parts) >= 2 and parts[0].strip().endswith(":"):
                mnemonic = parts[1].split()[0] if parts[1].split() else ""
                if FMA_MNEMONIC.match(mnemonic):
                    hits.append(f"{f}: {func}: {mnemonic}")
    return hits


def measured_stack(log: Path) -> list[str]:
    if not log.is_file():
        return []
    return [line for line in log.read_text(errors="replace").splitlines() if line.startswith("baremetal:")]


def short(title: str) -> str:
    return title.rsplit(":", 1)[-1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", required=True)
    ap.add_argument("--size", required=True, help="binutils size for the target")
    ap.add_argument("--objdump", required=True, help="binutils objdump for the target")
    ap.add_argument("--image", type=Path, required=True, help="the unit-test executable")
    ap.add_argument("--lib", type=Path, action="append", default=[], help="a static library to size and scan")
    ap.add_argument("--su-dir", type=Path, required=True, help="build folder holding the .su and .ci files")
    ap.add_argument("--log", type=Path, help="the unit-test log (bare-metal stack figures)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()

    search = [p for p in args.su_dir.rglob("*") if "/pic/" not in str(p)]
    su_files = sorted(p for p in search if p.suffix == ".su")
    ci_files = sorted(p for p in search if p.suffix == ".ci")
    out: list[str] = [f"Size report for target {args.target} (scripts/size-report.py)", ""]

    out += ["1. Static sizes in bytes (binutils size; libraries: sum over members)",
            f"  {'text':>9} {'data':>9} {'bss':>9}  file"]
    out += size_rows(args.size, [args.image] + args.lib)
    nm = args.size[: -len("size")] + "nm" if args.size.endswith("size") else "nm"
    out += linked_share(nm, args.image, args.lib)
    out.append("  Flash = text + data; static RAM = data + bss. The image includes the tests;")
    out.append("  'linked from' counts only what --gc-sections / the linker kept of each library.")
    measured = measured_stack(args.log) if args.log else []
    fig = re.search(r"stack high-water (\d+) of (\d+) bytes, heap (\d+) bytes", " ".join(measured))
    if fig:
        text, data, bss = (int(x) for x in run([args.size, str(args.image)]).splitlines()[-1].split()[:3])
        out.append(f"  Bare metal: flash {text + data} bytes; RAM {data + bss} static + {fig[3]} heap"
                   f" (newlib stdio) + {fig[2]} reserved stack, of which {fig[1]} used (measured).")
    out.append("  Largest static RAM objects:")
    out += largest_ram(nm, args.image, 6)
    out.append("")

    frames = read_su(su_files)
    out.append(f"2. Largest single stack frames (-fstack-usage, {len(su_files)} .su files)")
    for nbytes, func, kind, loc in frames[:15]:
        out.append(f"  {nbytes:>7}  {kind:<16} {func}  ({loc})")
    core = [f for f in frames if "flight_sw/" in f[3]]
    if core:
        out.append(f"  Largest frame in the flight core: {core[0][0]} bytes ({core[0][1]})")
    out.append("")

    g = read_ci(ci_files)
    out.append("3. Call-graph stack bound (-fcallgraph-info=su): deepest chain of frames")
    out.append("  Bound over code compiled here; C library and indirect calls add to it (listed).")
    roots = [t for t in g.frame if short(t) == "main"]
    # Entry points of the core: its global functions (static ones carry "file:" in the title).
    roots += sorted(t for t in g.frame if g.loc[t].startswith("flight_sw/") and ":" not in t)
    rows = []
    for r in roots:
        b = stack_bound(g, r)
        rows.append((b, r))
    main_rows = [x for x in rows if short(x[1]) == "main"]
    core_rows = sorted((x for x in rows if short(x[1]) != "main"), key=lambda x: -x[0].bytes)
    for b, r in main_rows + core_rows[:12]:
        flag = " RECURSION: unbounded" if b.recursive else ""
        out.append(f"  {b.bytes:>7}  {short(r)}{flag}")
        out.append(f"           path: {' > '.join(short(p) for p in b.path)}")
        libs = sorted(u for u in b.unknown if u != INDIRECT)
        if INDIRECT in b.unknown:
            out.append("           + indirect calls (function pointers)")
        if libs:
            out.append(f"           + outside the build: {', '.join(short(u) for u in libs[:12])}"
                       + (f" and {len(libs) - 12} more" if len(libs) > 12 else ""))
    out.append("")

    if measured:
        out.append("4. Measured at run time (bare metal, painted stack)")
        out += [f"  {m}" for m in measured]
        out.append("")

    scanned = args.lib + sorted(p for p in args.su_dir.rglob("tests/c/*.o"))
    hits = fma_scan(args.objdump, scanned)
    out.append(f"5. Fused multiply-add instructions in the core, KLU and test objects: {len(hits)}")
    out += [f"  {h}" for h in hits[:20]]
    args.out.write_text("\n".join(out) + "\n")
    print(f"size-report: wrote {args.out}")
    if hits:
        print(f"size-report: {len(hits)} fused multiply-add instructions found (see {args.out})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
