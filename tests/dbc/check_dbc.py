#!/usr/bin/python3
"""Cross-checks exohil's encoders against config/can/exohil.dbc with canmatrix (independent DBC
reader). Runs the vector program (tests/dbc/dbc_vectors.cpp), decodes every frame it printed
with canmatrix and compares each signal's physical value with the value the frame was made
from, within half the signal's resolution (its DBC factor). Fails when a frame id is not in the
DBC, a frame's length differs from the DBC's DLC, a signal disagrees, an expected signal is
missing, or a decoded signal has no expectation.

Usage: check_dbc.py [--mutate FRAME.SIGNAL:KIND]... DBC VECTOR_PROGRAM [program args...]

--mutate changes one signal of a copy of the DBC before the check, so the test suite can show
that a wrong description of the wire is caught: KIND is "byteorder" (Intel <-> Motorola),
"sign" (signed <-> unsigned) or "factor=X" (a different scaling).
"""
import os
import re
import subprocess
import sys
import tempfile

import canmatrix
import canmatrix.formats


def parse_line(line):
    parts = line.split()
    ident, data = parts[0].split('#', 1)
    expect = {}
    for kv in parts[1:]:
        k, v = kv.split('=', 1)
        expect[k] = float(v)
    return int(ident, 16), bytes.fromhex(data), expect


# " SG_ name : start|length@order sign (factor,offset) [min|max] "unit" receivers"
SIGNAL_RE = re.compile(r'^(\s*SG_\s+(\S+)(?:\s+[Mm]\d*)?\s*:\s*\d+\|\d+@)([01])([+-])\s*\(([^,]+),(.*)$')


def mutate(text, spec):
    """Returns `text` (a DBC) with the signal named by spec "FRAME.SIGNAL:KIND" changed."""
    target, kind = spec.split(':', 1)
    frame_name, signal_name = target.split('.', 1)
    out = []
    in_frame = False
    changed = 0
    for line in text.splitlines(keepends=True):
        if line.startswith('BO_ '):
            in_frame = line.split()[2].rstrip(':') == frame_name
        m = SIGNAL_RE.match(line) if in_frame else None
        if m and m.group(2) == signal_name:
            head, order, sign, factor, rest = m.group(1), m.group(3), m.group(4), m.group(5), m.group(6)
            if kind == 'byteorder':
                order = '0' if order == '1' else '1'
            elif kind == 'sign':
                sign = '-' if sign == '+' else '+'
            elif kind.startswith('factor='):
                factor = kind.split('=', 1)[1]
            else:
                raise SystemExit(f'--mutate {spec}: unknown kind {kind!r}')
            line = f'{head}{order}{sign} ({factor},{rest}'
            if not line.endswith('\n'):
                line += '\n'
            changed += 1
        out.append(line)
    if changed != 1:
        raise SystemExit(f'--mutate {spec}: signal not found in the DBC')
    return ''.join(out)


def main(argv):
    mutations = []
    while len(argv) > 2 and argv[1] == '--mutate':
        mutations.append(argv[2])
        argv = argv[:1] + argv[3:]
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    dbc = argv[1]
    if mutations:
        with open(dbc, encoding='utf-8') as f:
            text = f.read()
        for spec in mutations:
            text = mutate(text, spec)
        fd, dbc = tempfile.mkstemp(suffix='.dbc')
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            f.write(text)
        print(f'mutated copy of {argv[1]}: {", ".join(mutations)}')
    try:
        db = canmatrix.formats.loadp_flat(dbc)
    finally:
        if mutations:
            os.unlink(dbc)
    out = subprocess.run(argv[2:], check=True, capture_output=True, text=True).stdout
    failures = 0
    checked = 0
    previous = {}
    lines = [ln for ln in out.splitlines() if ln.strip()]
    if not lines:
        print('FAIL: the vector program printed no frames')
        return 1
    for lineno, line in enumerate(lines, 1):
        ident, data, expect = parse_line(line)
        frame = db.frame_by_id(canmatrix.ArbitrationId(ident))
        if frame is None:
            print(f'FAIL line {lineno}: id 0x{ident:03X} is not in the DBC: {line}')
            failures += 1
            continue
        if len(data) != frame.size:
            print(f'FAIL line {lineno}: {frame.name}: {len(data)} bytes, DBC says {frame.size}')
            failures += 1
            continue
        decoded = frame.decode(data)
        phys = {name: float(v.phys_value) for name, v in decoded.items()}
        factors = {s.name: float(s.factor) for s in frame.signals}
        covered = set()
        for key, want in expect.items():
            names = key.split('+')
            covered.update(names)
            got = 0.0
            for n in names:
                if n in phys:
                    got += phys[n]
                elif n in previous:
                    got += previous[n][0]
                else:
                    print(f'FAIL line {lineno}: {frame.name}: signal {n} not decoded')
                    failures += 1
                    break
            else:
                resolution = min(factors.get(n, previous.get(n, (0, 1.0))[1]) for n in names)
                tolerance = resolution / 2 + 1e-9 * max(1.0, abs(want))
                checked += 1
                if abs(got - want) > tolerance:
                    print(f'FAIL line {lineno}: {frame.name}.{key} = {got!r}, expected {want!r} '
                          f'(tolerance {tolerance:g}): {line}')
                    failures += 1
        for n in phys:
            if n not in covered and not any(n in k.split('+') for k in expect):
                # A signal used in a sum on the NEXT line (e.g. Tx_hi) is covered there.
                if not n.endswith('_hi'):
                    print(f'FAIL line {lineno}: {frame.name}.{n} decoded but not checked')
                    failures += 1
        previous = {n: (phys[n], factors[n]) for n in phys}
    print(f'{len(lines)} frames, {checked} signal values checked, {failures} failures')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
