#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, then configures, builds and runs a small
# consumer project (tests/package/consumer) against it with find_package(exohil), as a user's
# own controller or tool project would; and runs an installed tool, which must find the
# installed configuration. Usage: install_and_consume.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
prefix=$(mktemp -d /tmp/exohil-install.XXXXXX)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix.log" 2>&1 || { cat "$prefix.log"; exit 1; }
rm -f "$prefix.log"
for f in lib/cmake/exohil/exohilConfig.cmake lib/libexo_hil.a include/exo/hil/can_channel.hpp \
         include/exo/model/model.hpp share/exohil/config/can/exohil.dbc \
         share/exohil/config/devices/cst_drive.eds share/exohil/urdf/exoskeleton.urdf bin/exo-sim \
         bin/exo-controller bin/exo-candecode bin/exo-candiff bin/exo-validate lib/libexo_validate.a \
         share/exohil/scripts/plot_validation.py; do
  [ -e "$prefix/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
echo "installed into $prefix: $(find "$prefix" -type f | wc -l) files"
cmake -S "$src/tests/package/consumer" -B "$prefix/consumer-build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$prefix/consumer-build" > /dev/null
"$prefix/consumer-build/consumer"
# An installed tool reads the installed configuration, not the source tree's: with a key the
# reader refuses added to the installed sim.yaml, the installed exo-sim must refuse naming it.
echo "no_such_key: 1" >> "$prefix/share/exohil/config/sim.yaml"
out=$("$prefix/bin/exo-sim" --scenario elbow_flexion@1.5 2>&1 || true)
echo "$out" | grep -q "$prefix/share/exohil/config/sim.yaml" ||
  { echo "FAIL: the installed exo-sim did not read $prefix/share/exohil/config/sim.yaml:"; echo "$out" | head -3; exit 1; }
echo "installed exo-sim reads the installed configuration: $(echo "$out" | head -1)"
echo PASS
