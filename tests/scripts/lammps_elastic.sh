#!/usr/bin/env bash
# The elastic energy of a run imported from LAMMPS (chute dem import-lammps) against closed forms,
# with chute's own run of the same scene beside it:
#   1. one grain sliding down a 70 deg base (tan 70 > 7/2 mu_w: it slides for ever), at rest
#      normally once the dashpot has damped the landing: F_n = m g cos(theta), and the
#      tangential spring held at the Coulomb cap, k_t xi = mu_w F_n (tangential_spring_coulomb.hpp),
#      E = F_n^2/(2 k_n,w) + (mu_w F_n)^2/(2 k_t,w)   (normal_spring_dashpot.hpp)
#   2. two grains stacked on a level base, at rest: the base carries 2 m g, the pair m g, no
#      tangential force: E = (2 m g)^2/(2 k_n,w) + (m g)^2/(2 k_n)
# Both imported energies must hold every spring exactly (elastic_energy_inexact_contacts = 0)
# and match the closed form to 1e-9 (the dashpots' transients are below e^-30 at the end). A run
# with k_n,w 1 % off in LAMMPS must miss the first (the check can fail).
# usage: lammps_elastic.sh CHUTE      exit 77 (skipped) without lmp
set -euo pipefail
CHUTE=$1
PY=/usr/bin/python3
command -v lmp >/dev/null || { echo "SKIP: no lmp (.ci/setup-deps.sh installs Debian's lammps)"; exit 77; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }
# data FILE Z...: grains of diameter 1 and mass 1 (density 6/pi) at x = y = 5, heights Z
data() {
  local f=$1 n=0
  shift
  { echo "closed-form grains"; echo "$# atoms"; echo "1 atom types"
    echo "0 10 xlo xhi"; echo "0 10 ylo yhi"; echo "0 4 zlo zhi"; echo; echo "Atoms"; echo
    for z in "$@"; do n=$((n + 1)); echo "$n 1 1.0 1.9098593171027440 5.0 5.0 $z"; done; } >"$f"
}
data "$W/slide.data" 0.5
data "$W/stack.data" 0.5 1.5
COMMON=(--set geometry.length=10 --set geometry.width=periodic --set geometry.y_period=10
        --set contact.limit_damping=false --set contact.stiffness=2e4
        --set output.series_interval=0.5 --set 'output.diagnostics=["fields"]'
        --set run.checkpoint_interval=0 --set run.checkpoint_wall_seconds=0)
run_both() { # NAME ANGLE_DEG DURATION: chute's run and LAMMPS's, imported
  local name=$1 angle=$2 duration=$3
  local sets=("${COMMON[@]}" --set "geometry.angle_deg=$angle" --set "run.duration=$duration"
              --set "initial.lammps_data=$W/$name.data")
  "$CHUTE" dem export-lammps "${sets[@]}" -o "$W/$name" >/dev/null
  "$CHUTE" dem run "${sets[@]}" --threads 1 --quiet -o "$W/$name.chute.h5" >/dev/null
  (cd "$W/$name" && lmp -in in.chute.lmp -screen none) || fail "LAMMPS ($name) failed"
  "$CHUTE" dem import-lammps "$W/$name" -o "$W/$name.lammps.h5" --quiet >/dev/null
}
# The wall dashpot damps at gamma_n,w/2 = 10/time, the pair's at gamma_n/2 = 1.8/time (e = 0.972)
run_both slide 70 3
run_both stack 0 20
check() { # CASE FILE...: the last elastic energy of each file against the closed form
  "$PY" - "$@" <<'PYEOF'
import math, re, sys
import h5py
case, files = sys.argv[1], sys.argv[2:]
head = open(files[0].rsplit(".", 2)[0] + "/in.chute.lmp").read()
consts = lambda kind: [float(x) for x in re.search(
    kind + r":\s+k_n (\S+), k_t (\S+), gamma_n (\S+), gamma_t (\S+), mu (\S+)", head).groups()]
kn, kt, _, _, _ = consts("grain-grain")
knw, ktw, _, _, muw = consts("grain-wall")
if case == "slide":
    fn = math.cos(math.radians(70.0))
    want = fn**2 / (2 * knw) + (muw * fn) ** 2 / (2 * ktw)
else:
    want = 2.0**2 / (2 * knw) + 1.0 / (2 * kn)
bad = 0
for f in files:
    with h5py.File(f, "r") as h:
        o = h["observables"]
        got = float(o["elastic_energy/value"][-1])
        rel = abs(got - want) / want
        note = ""
        if "elastic_energy_inexact_contacts" in o:
            inexact = int(o["elastic_energy_inexact_contacts/value"][-1])
            inc = o["elastic_energy"].attrs["includes"]
            inc = inc.decode() if isinstance(inc, bytes) else inc
            note = f", inexact contacts {inexact}; includes: {inc[:48]}..."
            bad += inexact != 0
        print(f"{case}: {f.rsplit('/', 1)[1]}: E = {got:.12e}, closed form {want:.12e}, rel {rel:.1e}{note}")
        bad += not rel < 1e-9
sys.exit(1 if bad else 0)
PYEOF
}
check slide "$W/slide.chute.h5" "$W/slide.lammps.h5" || fail "the sliding grain's elastic energy"
check stack "$W/stack.chute.h5" "$W/stack.lammps.h5" || fail "the stack's elastic energy"
# The control: the base 1 % stiffer in LAMMPS only must miss the closed form.
cp -r "$W/slide" "$W/stiff"
sed -i 's|^fix base all wall/gran hooke/history 20000 |fix base all wall/gran hooke/history 20200 |' "$W/stiff/in.chute.lmp"
grep -q "hooke/history 20200 " "$W/stiff/in.chute.lmp" || fail "the control's k_n was not changed"
rm -f "$W/stiff"/{grains,pairs}.dump
(cd "$W/stiff" && lmp -in in.chute.lmp -screen none) || fail "LAMMPS (control) failed"
"$CHUTE" dem import-lammps "$W/stiff" -o "$W/stiff.lammps.h5" --quiet >/dev/null
if check slide "$W/stiff.lammps.h5" >"$W/control.txt"; then
  cat "$W/control.txt"; fail "k_n,w 1 % off still matches the closed form: the check cannot tell"
fi
echo "control (k_n,w + 1 % in LAMMPS): misses the closed form as it must"
echo "lammps elastic energy: ok"
