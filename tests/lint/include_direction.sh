#!/usr/bin/env bash
# The direction of every dependency arrow between exohil's folders, from the #include lines
# (docs/architecture.md "Layers"):
#   support/    includes nothing of exohil: the configuration reader every layer shares
#   cli/        includes nothing else of exohil: every folder's tools can use it
#   model/      includes only support/ and no Bullet: the bodies' description stands alone
#               (its tool exo-make-arm uses exo/cli/, the tools' option parsing)
#   hil/        includes nothing of model/, sim/ or controller/: the wire knows no robot model
#   sim/        includes model/ and hil/, never controller/
#   controller/ includes model/ and hil/, never sim/ and no Bullet
#   controller's safety/ and signals/ include nothing of the wire (exo/hil)
# Prints each offending line (file:line: text) and exits 1 when there is one.
# Usage: include_direction.sh SOURCE_DIR
#        include_direction.sh --self-test   (a scratch tree whose sim/ includes the controller
#                                            and whose model/ includes Bullet must fail, naming both)
set -uo pipefail
if [ "${1:-}" = --self-test ]; then
  d=$(mktemp -d)
  trap 'rm -rf "$d"' EXIT
  mkdir -p "$d/sim/src" "$d/model/src"
  echo '#include "exo/controller/law/control_law.hpp"' > "$d/sim/src/a.cpp"
  echo '#include <btBulletDynamicsCommon.h>' > "$d/model/src/b.cpp"
  out=$(bash "$0" "$d"); rc=$?
  echo "$out"
  if [ "$rc" -eq 1 ] && grep -q 'sim/src/a.cpp' <<< "$out" && grep -q 'model/src/b.cpp' <<< "$out"; then
    echo "include_direction: self-test ok: both wrong arrows reported"; exit 0
  fi
  echo "include_direction: self-test FAILED: exit $rc"; exit 1
fi
cd "${1:-$(dirname "$0")/../..}" || exit 2
status=0
rule() {  # rule DESCRIPTION PATTERN DIR...
  local what=$1 pattern=$2; shift 2
  local hits
  hits=$(grep -rnE --include='*.hpp' --include='*.cpp' --include='*.h' "^[[:space:]]*#[[:space:]]*include[[:space:]]*[<\"]($pattern)" "$@" 2>/dev/null)
  if [ -n "$hits" ]; then
    echo "include_direction: $what:"
    echo "$hits" | sed 's/^/  /'
    status=1
  else
    echo "include_direction: ok: $what"
  fi
}
bullet='btBulletDynamicsCommon|BulletDynamics/|BulletCollision/|LinearMath/|Bullet3'
rule "support/ includes nothing of exohil" 'exo/(hil|model|sim|controller)/' support
rule "model/ includes no other exohil folder" 'exo/(hil|sim|controller)/' model
rule "model/ includes no Bullet" "$bullet" model
rule "cli/ includes nothing else of exohil" 'exo/(hil|model|sim|controller)/' cli
rule "hil/ includes no model, simulator or controller" 'exo/(model|sim|controller)/' hil
rule "sim/ includes nothing of controller/" 'exo/controller/' sim
rule "controller/ includes nothing of sim/" 'exo/sim/' controller
rule "controller/ includes no Bullet" "$bullet" controller
rule "validate/ includes nothing of controller/, sim/ or model/ (it judges any master's log)" \
  'exo/(controller|sim|model)/' validate
rule "safety/ and signals/ include nothing of the wire" 'exo/hil/' \
  controller/include/exo/controller/safety controller/src/safety \
  controller/include/exo/controller/signals controller/src/signals
exit $status
