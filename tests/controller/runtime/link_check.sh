#!/usr/bin/env bash
# One binary for both worlds: exo-controller must link neither Bullet nor
# anything under sim/. Fails when
#   1. its dynamic section (readelf -d) or ldd names a libBullet* / libexo_sim library;
#   2. it defines any exo::sim symbol or any Bullet class (nm -C: exo::sim::, bt[A-Z]...);
#   3. its DWARF compilation units (the object files linked in) name a source under sim/;
#   4. CMake's link closure of the target (written at configure time) reaches exo_sim, a
#      Bullet target, or a library whose source folder is under sim/.
# To show the checks can fail, the same checks 1-2 are run on exo-sim, which must trip them.
# Usage: link_check.sh EXO_CONTROLLER CLOSURE_FILE SOURCE_DIR EXO_SIM
set -euo pipefail
bin=${1:?usage}; closure=${2:?usage}; src=${3:?usage}; sim=${4:?usage}
fail=0
work=$(mktemp -d /tmp/exo-link-check.XXXXXX)
trap 'rm -rf "$work"' EXIT

bullet_libs() { { readelf -d "$1" | grep NEEDED; ldd "$1" 2>/dev/null || true; } |
  grep -Ei 'libBullet|libLinearMath|exo_sim' || true; }
sim_symbols() { nm -C "$1" 2>/dev/null | grep -E ' [TtWwVvDdBbRr] ' |
  grep -E 'exo::sim::|[^a-zA-Z_]bt(MultiBody|DiscreteDynamicsWorld|CollisionWorld|Vector3|Transform)' |
  head -5 || true; }

found=$(bullet_libs "$bin")
if [ -n "$found" ]; then echo "FAIL: exo-controller links Bullet/exo::sim libraries:"; echo "$found"; fail=1; fi
found=$(sim_symbols "$bin")
if [ -n "$found" ]; then echo "FAIL: exo-controller contains exo::sim or Bullet symbols:"; echo "$found"; fail=1; fi

# Compilation units: every object linked in names its source file in DW_AT_name (depth 1 = the
# compile-unit DIEs only), relative to DW_AT_comp_dir where the compiler was given a relative
# path (ccache with base_dir set does that): resolved against it.
readelf --debug-dump=info --dwarf-depth=1 "$bin" > "$work/cus.txt" 2>/dev/null || true
if grep -q DW_TAG_compile_unit "$work/cus.txt"; then
  awk '/DW_TAG_compile_unit/ {if (cu && name != "") print dir "\t" name; cu = 1; name = ""; dir = ""; next}
       cu && /DW_AT_name/ {name = $NF} cu && /DW_AT_comp_dir/ {dir = $NF}
       END {if (cu && name != "") print dir "\t" name}' "$work/cus.txt" |
    while IFS=$'\t' read -r dir name; do
      case $name in /*) echo "$name" ;; *) realpath -m "$dir/$name" ;; esac
    done > "$work/cu_names.txt"
  cus=$(grep -E "^$src/sim/|/sim/(src|tools|include)/" "$work/cu_names.txt" || true)
  if [ -n "$cus" ]; then echo "FAIL: objects from sim/ are linked in:"; echo "$cus"; fail=1; fi
  ncu=$(grep -c "^$src/" "$work/cu_names.txt" || true)
  echo "exo-controller: $(wc -l < "$work/cu_names.txt") compilation units ($ncu from this source tree), none from sim/"
  [ "$ncu" -gt 0 ] || { echo "FAIL: no compilation unit of this tree found (DWARF format?)"; fail=1; }
else
  echo "note: no debug info in $bin; compilation-unit check skipped"
fi

bad=$(grep -Ei '^(exo_sim|exo::sim)$|bullet|^source-dir:.*/sim(/|$)' "$closure" || true)
if [ -n "$bad" ]; then echo "FAIL: the CMake link closure of exo-controller reaches:"; echo "$bad"; fail=1; fi
grep -q '^exo_controller$' "$closure" || { echo "FAIL: closure file does not list exo_controller (stale?)"; fail=1; }

# The checks must be able to fail: exo-sim links Bullet and defines exo::sim symbols.
[ -n "$(bullet_libs "$sim")$(sim_symbols "$sim")" ] || { echo "FAIL: the checks do not detect Bullet/exo::sim in exo-sim itself"; fail=1; }

[ "$fail" -eq 0 ] || exit 1
echo "exo-controller: no Bullet library, no exo::sim or Bullet symbol, no object from sim/; link closure: $(tr '\n' ' ' < "$closure")"
