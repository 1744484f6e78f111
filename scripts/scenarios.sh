#!/usr/bin/env bash
# Writes deploy/scenarios/*.toml: the `longwall` preset on 40 supports (as
# `longwall sim --preset longwall --supports 40 --duration 800 --record-every 250
# --print-config` prints it)
# with each scenario's own tables appended. Run it after changing the preset;
# crates/scenario (presets::longwall tests) fails while a scenario file is stale.
#   scripts/scenarios.sh [path/to/longwall]
set -euo pipefail
cd "$(dirname "$0")/.."
longwall=${1:-target/release/longwall}
[[ -x $longwall ]] || { echo "build first: cargo build --release (or pass the binary)" >&2; exit 1; }

# 800 s: the natural 634.5 s leaves no room for a pass that waits for a lagging support.
base() { "$longwall" sim --preset longwall --supports 40 --duration 800 --record-every 250 --print-config; }

write() { # name; the header (comment lines) and the scenario's tables come on stdin, split by a line "---"
    local name=$1 text header tables
    text=$(cat)
    header=${text%%$'\n'---$'\n'*}
    tables=${text#*$'\n'---$'\n'}
    { printf '%s\n' "$header"; base; printf '\n%s\n' "$tables"; } > "deploy/scenarios/$name.toml"
    echo "wrote deploy/scenarios/$name.toml"
}

write hard-spot <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with a hard spot. Run: `longwall sim deploy/scenarios/hard-spot.toml` (the preset's
# cooperation, `governor`); add `--cooperation none` to see the face without it.
#
# A hard spot (a roll of harder floor, a heap of spill in front of the pans) over supports
# 18-22, across the middle of the web (ram travel -0.1 ... +0.2 m, ramped in and out over
# 5 cm): 150 kN more resistance, 250 kN sliding (275 kN break-away) in all against the
# annulus push of 340 kN. Not a stall: full opening still drives 6.9 mm/s
# (v = k_t u sqrt((A2 Ps - A1 Pr - F)/(A1^3 + A2^3)), pinned by a test), but the plan wants up
# to 8.3 mm/s there, so the five supports crawl behind their plan. (No source gives a hard
# spot's resistance: the magnitude is chosen to slow the ram, not to stall it;
# deploy/scenarios/stalled-ram.toml holds a ram that cannot move at all.) Without
# cooperation the connectors around them lock and their neighbours drag them; with the
# governor the neighbours slow and hold, and catch up once the hard spot is passed.
---
# the hard spot
[[resistance.hard_spots]]
supports = [18, 22]
travel_m = [-0.1, 0.2]
ramp_m = 0.05
extra_n = 150000.0
EOF

write weak-ram <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with a weak ram. Run: `longwall sim deploy/scenarios/weak-ram.toml` (the preset's
# cooperation, `governor`); add `--cooperation none` to see the face without it.
#
# Support 20's supply branch is throttled (a half-closed isolation valve, a kinked hose): its
# valve meters from half of the main's pressure, 15.8 MPa, and the annulus pushes with
# 0.5·A2·Ps − A1·Pr = 160 kN against 125 kN of break-away (a quarter, 7.9 MPa, would leave
# 70 kN: a stall). Against the 100 kN resistance full opening then drives only 5.6 mm/s
# (pinned by a test): the ram falls behind during the plan's fast middle
# (8.3 mm/s). Without cooperation its connectors lock and its neighbours pull it along; with
# the governor they wait for it.
---
# the weak ram
[[overrides]]
supports = [20, 20]
supply_pressure_scale = 0.5
EOF

write failed-support <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with a failed support. Run: `longwall sim deploy/scenarios/failed-support.toml` (the
# preset's cooperation, `governor`); add `--cooperation none` to see the face without it.
#
# Support 20's stroke sensor is lost mid-push (t = 300 s, 85 s into its 210 s push) for 60 s.
# Its sensor watch declares it degraded at once and puts it in the safe state (valve centred,
# the ram locked by its oil) until the readings are back, then it takes over where it stands
# and catches up. Without cooperation its neighbours push on: the connectors lock and the
# chain drags the failed support's pan against its relief valve. With the governor the
# neighbours hold while it is degraded, and the face moves on together once it is back.
---
# the lost sensor
[[faults]]
kind = "sensor-dropout"
support = 20
at_s = 300.0
for_s = 60.0
EOF

write stalled-ram <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with a ram that cannot move. Run: `longwall sim deploy/scenarios/stalled-ram.toml` (the
# preset's cooperation, `governor`); add `--cooperation none` to see the face without it.
#
# Support 20's pan is held for good (a pan jammed against a fallen roof block, a broken pan
# side): 300 kN more resistance over its whole travel, 425 kN of break-away against the annulus
# push of 340 kN. The ram stalls at once and stays stalled: no fault clears. How the face ends
# is the cooperative mode's to say: without cooperation the chain drags the stalled pan (the
# connectors carry the difference), with the governor the neighbours hold for it. The run goes
# to its end either way; after 3 s at full opening without 5 mm of progress the support
# declares itself stalled (`controller.stall_watch`): the terminal names it once, and
# `faults.stalled` in summary.json lists it; `face.short_of_target` names the supports that never reached
# their target. Not freed within 30 s it is left behind (`faults.left_behind`, named once). Set
# `controller.stall_watch.on_stall = "stop"` to stop the face there instead (exit status 3, the
# support, the tick and the chain's load in the error), or `conveyor.drag_share_of_rating` to
# let the governor's neighbours drag it within that share of the rating and go around it once
# it is left behind (docs/control.md, "Dragging a stalled neighbour").
---
# the stalled ram
[[overrides]]
supports = [20, 20]
extra_resistance_n = 300000.0
EOF

write stalled-pair <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with two neighbouring rams that cannot move. Run:
# `longwall sim deploy/scenarios/stalled-pair.toml` (the preset's cooperation, `governor`);
# add `--cooperation none` to see the face without it.
#
# Supports 17 and 18 push into a roof fall across two pans: 589 kN more resistance each over
# their whole travel, more than the ram's 340 kN push plus what one neighbour's connector can
# pass on, so neither moves on its own and each holds the other back. Both stall at once and
# for good; each declares it (`faults.stalled` in summary.json, named once on the terminal).
# As with `stalled-ram.toml`, the cooperative mode says how the face ends, and
# `controller.stall_watch.on_stall = "stop"` stops it where the first is left behind instead.
---
# the stalled pair
[[overrides]]
supports = [17, 18]
extra_resistance_n = 588876.0
EOF

write weak-stalled-ram <<'EOF'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face,
# with a weak ram that cannot overcome its load. Run:
# `longwall sim deploy/scenarios/weak-stalled-ram.toml` (the preset's cooperation,
# `governor`); add `--cooperation none` to see the face without it.
#
# Support 20's ram has half its supply pressure (a leaking supply hose or valve: 160 kN of
# annulus push, as in `weak-ram.toml`) and pushes against 100 kN more resistance than its
# neighbours (a floor heave under its pan): 225 kN of break-away against its 160 kN, so it
# stalls at once and for good, and declares it (`faults.stalled`). Neither fault alone stalls
# it: the weak ram alone is slow (`weak-ram.toml`), and the full push of 340 kN breaks the
# 225 kN away.
---
# the weak ram under a load it cannot move
[[overrides]]
supports = [20, 20]
supply_pressure_scale = 0.5
extra_resistance_n = 100000.0
EOF

# Many shears (docs/shears.md): the `longwall` preset on 40 supports over 10 passes, the shields
# advancing after every push, as `longwall sim --preset longwall --supports 40 --passes 10
# --record-every 1000 --print-config` prints it, with each scenario's tables appended.
shears_base() { "$longwall" sim --preset "$1" --supports 40 --passes 10 --record-every 1000 --print-config; }

write_shears() { # name preset tables; the header from stdin, on the shears' base of that preset
    local name=$1 preset=$2 tables=$3 header
    header=$(cat)
    { printf '%s\n' "$header"; shears_base "$preset"; printf '\n%s\n' "$tables"; } > "deploy/scenarios/$name.toml"
    echo "wrote deploy/scenarios/$name.toml"
}

# The soft zone both soft-floor scenarios stand on.
soft_zone='# the soft zone
[[advance.floor.zones]]
supports = [15, 24]
kind = "soft"
shortfall_m = 0.005'

write_shears soft-floor longwall "$soft_zone" <<'EOF2'
# The `longwall` preset (deploy/longwall.toml documents its numbers) on a 40-support face over
# 10 passes of the shearer, cut in both directions, each support's shield advancing after its
# push (docs/shears.md). Run: `longwall sim deploy/scenarios/soft-floor.toml` (no alignment:
# every push a full web to the target stroke); add `--alignment offsets` (the face computer's
# corrections from an inertial unit's face line) or `--alignment neighbours`.
#
# Supports 15-24 stand on soft floor (a wet mudstone band): each of their advances falls 5 mm
# shorter than elsewhere, tapered over the floor field's correlation length at the zone's
# edges. No source gives a soft floor's shortfall per advance: 5 mm is chosen to show the
# mechanism within 10 passes, not as a measured figure. Without alignment the zone's pans fall
# behind by about that much on every pass; with it the face stays within the bound
# docs/shears.md states.
EOF2

write_shears soft-floor-installed longwall-installed "$soft_zone" <<'EOF2'
# `soft-floor.toml` as today's practice runs it: the `longwall-installed` preset (on/off
# valves, a target stroke with neighbour interlocks, the shields' stroke sensors;
# deploy/longwall-installed.toml documents it) on the same 40 supports, the same floor and the
# same 10 passes. Run: `longwall sim deploy/scenarios/soft-floor-installed.toml`, with
# `--alignment offsets` or `--alignment neighbours` for the face kept straight.
EOF2

# A short, quick face of many shears for tests and first tries: 10 supports, a 0.2 m web cut at
# 30 m/min with a 17.5 m snake (a pass lasts 106.5 s), 2 passes.
quick() {
    "$longwall" sim --preset longwall --supports 10 --passes 2 --record-every 10 --print-config |
        sed -e 's/^web_m = .*/web_m = 0.2/' \
            -e 's/^shearer_speed_m_per_min = .*/shearer_speed_m_per_min = 30.0/' \
            -e 's/^snake_length_m = .*/snake_length_m = 17.5/' \
            -e 's/^settle_s = .*/settle_s = 5.0/' \
            -e 's/^allowance_s = .*/allowance_s = 30.0/' \
            -e 's/^duration_s = .*/duration_s = 213.0/'
}
{
    cat <<'EOF2'
# A short face of many shears, quick to run: the `longwall` preset's rams, valves and chain on
# 10 supports, a 0.2 m web cut at 30 m/min behind a 17.5 m snake, 2 passes in both directions
# (106.5 s each: the pushes, then 30 s kept for the shields' advances). Run:
# `longwall sim deploy/scenarios/shears-quick.toml`, or `longwall run` on it (the tests check
# that the two agree bit for bit, and that a support killed during its advance ends where it
# would have). docs/shears.md gives the model.
EOF2
    quick
} > deploy/scenarios/shears-quick.toml
echo "wrote deploy/scenarios/shears-quick.toml"
