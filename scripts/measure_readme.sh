#!/usr/bin/env bash
# Re-run every measurement quoted in the README into $1 (default runs/readme). Sequential on
# purpose: the timings are only comparable when nothing else runs (the survival grids at the
# end use two processes: they time nothing). About 2 hours: the survival grids take 7-12 min
# each here, 10-20 min under the paper conditions; README and docs/walking.md quote them).
set -euo pipefail
OUT="${1:-runs/readme}"
mkdir -p "$OUT"
run() { local name="$1"; shift; qpforce run "$@" --quiet --out "$OUT/$name" | head -1; }
run squat_default squat --duration 10
run squat_ff squat --duration 10 --feedforward
run squat_stiff squat --duration 10 --gains stiff
run squat_m12 squat --duration 10 --plant-mass-scale 1.2
run squat_nobase squat --duration 20 --no-base-attitude
for d in pinv qp-unilateral/proxqp qp-pyramid/proxqp qp-pyramid/daqp qp-pyramid/osqp socp-cone; do
    run "squat_${d//\//_}" squat --duration 10 --distributor "$d"
done
for d in pinv qp-pyramid/daqp socp-cone; do
    run "slip_${d//\//_}" squat --gains stiff --mu 0.1 --push 3:200,0,0:0.1 --duration 6 --distributor "$d"
done
run slip_outer squat --gains stiff --mu 0.1 --push 3:200,0,0:0.1 --duration 6 \
    --distributor qp-pyramid/daqp --distributor-option pyramid=outer
run reach_pinv reach --duration 15
run reach_daqp reach --duration 15 --distributor qp-pyramid/daqp
run energy squat --gcomp-only --set squat_amplitude_m=0 --set torso_pitch_amplitude_rad=0 \
    --push 1.0:60,0,0:0.1 --duration 3 --energy
run walk_driven driven-walk --duration 25
run walk_driven_nopush driven-walk --duration 10 --set pushes=none
run walk_speed speed-walk --duration 12
qpforce bench --duration 3 --json "$OUT/bench.json" | grep -v timing
# Model II, the table, the public G1
run squat_model2 squat --robot model2 --duration 10
run squat_model2_daqp squat --robot model2 --duration 10 --distributor qp-pyramid/daqp
for d in pinv qp-pyramid/daqp socp-cone; do
    run "table_${d//\//_}" table-lean --duration 10 --distributor "$d"
    run "table_mu03_${d//\//_}" table-lean --duration 10 --mu 0.3 --distributor "$d"
done
run squat_g1 squat --robot g1 --duration 10
run squat_g1_daqp squat --robot g1 --duration 10 --distributor qp-pyramid/daqp
# (the bisections and the realistic speed-loop and capture-point runs below are quoted at the
# paper's CoM height, 0.80 m: --set com_height_m=0.8)
qpforce push-study --scenario speed-walk --set speed_mps=0.5 --set pushes=none --set com_height_m=0.8 \
    --set speed_gain_Ns_per_m=200 --set speed_integral_gain_N_per_m=0 \
    --distributors pinv,qp-unilateral/daqp --push-time 4 --settle 3 --resolution 100 \
    --out "$OUT/push_study_walk" | tail -3
qpforce push-study --scenario driven-walk --set pushes=none --set com_height_m=0.8 \
    --distributors pinv,qp-unilateral/daqp --push-time 5 --settle 3 --resolution 100 \
    --out "$OUT/push_study_driven_walk" | tail -3
qpforce bench --problems random --no-loop --json "$OUT/bench_random.json" | tail -8
# survival grids (two processes)
# the walking height (docs/walking.md, "The legs' reach"): 1000 / 1500 N from 4 directions
for h in 0.80 0.70 0.65 0.60; do
    qpforce push-study --scenario driven-walk --set pushes=none --set com_height_m=$h \
        --distributors pinv --directions 4 --forces 1000,1500 --push-times 5.0,5.1,5.2,5.3 \
        --settle 3 --jobs 2 --out "$OUT/push_grid_height_$h" | tail -1
done
for h in 0.80 0.65; do
    qpforce push-study --scenario speed-walk --set pushes=none --set com_height_m=$h \
        --set speed_gain_Ns_per_m=200 --set speed_integral_gain_N_per_m=0 \
        --distributors pinv --directions 4 --forces 1000,1500 --push-times 4.0,4.1,4.2,4.3 \
        --settle 3 --jobs 2 --out "$OUT/push_grid_speed_height_$h" | tail -1
done
qpforce push-study --scenario driven-walk --set pushes=none \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 5.0,5.1,5.2,5.3 --settle 3 --jobs 2 --out "$OUT/push_grid_driven_walk" | tail -9
qpforce push-study --scenario speed-walk --set pushes=none \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 4.0,4.1,4.2,4.3 --settle 3 --jobs 2 --out "$OUT/push_grid_speed_walk" | tail -9
# the torso reference (docs/walking.md, "The torso and the pelvis"): 64 pushes of 1500 N, and
# the logged falls of the world-frame torso
for rule in world follow-pelvis waist-gated; do
    qpforce push-study --scenario driven-walk --set pushes=none --set swc.torso=$rule \
        --distributors pinv --forces 1500 --push-times 5.0,5.05,5.1,5.15,5.2,5.25,5.3,5.35 \
        --settle 3 --jobs 2 --out "$OUT/push_grid_torso_$rule" | tail -3
    run "torso_${rule}_315" driven-walk --set pushes=none --set swc.torso=$rule \
        --push 5.0:1060.66,-1060.66,0:0.1 --duration 8
    run "torso_${rule}_225" driven-walk --set pushes=none --set swc.torso=$rule \
        --push 5.15:-1060.66,-1060.66,0:0.1 --duration 8
    run "torso_${rule}_0" driven-walk --set pushes=none --set swc.torso=$rule \
        --push 5.05:1500,0,0:0.1 --duration 8
done
# what engages the torso rule (docs/walking.md, "What engages the rule"): the sweep's walk and
# the grids with each rule, the rule engaged without the hold, the speed walk's 500 N case
for rule in world follow-pelvis waist-gated; do
    qpforce robustness --scenarios walk --jobs 2 --set swc.torso=$rule \
        --out "$OUT/robustness_walk_torso_$rule" --quiet | tail -17
done
qpforce push-study --scenario driven-walk --set pushes=none --set swc.torso=follow-pelvis \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 5.0,5.1,5.2,5.3 --settle 3 --jobs 2 --out "$OUT/push_grid_driven_follow" | tail -9
qpforce push-study --scenario speed-walk --set pushes=none --set swc.torso=follow-pelvis \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 4.0,4.1,4.2,4.3 --settle 3 --jobs 2 --out "$OUT/push_grid_speed_follow" | tail -9
run torso_hold0_315 driven-walk --set pushes=none --set swc.torso_hold_s=0 \
    --push 5.0:1060.66,-1060.66,0:0.1 --duration 8
qpforce push-study --scenario driven-walk --set pushes=none --set swc.torso_hold_s=0 \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 5.0,5.1,5.2,5.3 --settle 3 --jobs 2 --out "$OUT/push_grid_driven_hold0" | tail -9
for plant in slope_deg=15 "com_offset_m=[0.1,0,0]" ground_time_constant_s=0.1; do
    run "torso_hold0_${plant%%=*}" speed-walk --set speed_mps=0.5 --set pushes=none \
        --set swc.torso_hold_s=0 --plant "$plant" --duration 10
done
for rule in waist-gated follow-pelvis; do
    run "torso_${rule}_speed_45" speed-walk --set pushes=none --set swc.torso=$rule \
        --push 4.3:353.55,353.55,0:0.1 --duration 7.3
done
for d in pinv qp-unilateral/daqp qp-pyramid/daqp; do
    run "latency_walk_${d//\//_}" speed-walk --set speed_mps=0.5 --set pushes=none \
        --fault latency_ticks=5 --distributor "$d" --duration 10
done
# the driven-walk grid on a plant that differs from the model (docs/results/walking.md)
for rule in waist-gated follow-pelvis world; do
    qpforce push-study --scenario driven-walk --set pushes=none --set swc.torso=$rule \
        --plant "com_offset_m=[0.03,0.01,0]" --plant inertia_scale=1.2 --plant-mass-scale 1.05 \
        --distributors pinv --forces 500,1000,1500 --push-times 5.0,5.1,5.2,5.3 --settle 3 \
        --jobs 2 --out "$OUT/push_grid_plant_$rule" | tail -5
done
for plant in "--plant com_offset_m=[0.03,0.01,0]" "--plant inertia_scale=1.2" \
        "--plant-mass-scale 1.05"; do
    # shellcheck disable=SC2086
    qpforce push-study --scenario driven-walk --set pushes=none $plant --distributors pinv \
        --forces 500,1000,1500 --push-times 5.0,5.1,5.2,5.3 --settle 3 --jobs 2 \
        --out "$OUT/push_grid_plant_one" | tail -5
done
run driven_walk_com_offset driven-walk --set pushes=none --plant "com_offset_m=[0.03,0.01,0]" \
    --duration 12
qpforce push-study --scenario speed-walk --set pushes=none --plant "com_offset_m=[0.03,0.01,0]" \
    --plant inertia_scale=1.2 --plant-mass-scale 1.05 --distributors pinv --forces 500,1000,1500 \
    --push-times 4.0,4.1,4.2,4.3 --settle 3 --jobs 2 --out "$OUT/push_grid_plant_speed" | tail -5
run walk_speed_nopush speed-walk --duration 9 --set pushes=none
run walk_speed_nopush_unilateral speed-walk --duration 9 --set pushes=none \
    --distributor qp-unilateral/daqp
run walk_speed_nopush_pyramid speed-walk --duration 10 --set pushes=none \
    --distributor qp-pyramid/daqp
run walk_speed_nopush_socp speed-walk --duration 10 --set pushes=none --distributor socp-cone
run walk_speed_500 speed-walk --duration 12 --set "pushes=[[4.0,-500,0]]"
run walk_speed_500_unilateral speed-walk --duration 12 --set "pushes=[[4.0,-500,0]]" \
    --distributor qp-unilateral/daqp
run walk_speed_unilateral speed-walk --duration 12 --distributor qp-unilateral/daqp
# the paper's simulation conditions (docs/walking.md): the five pushes at four shifts, the speed
# walk at four push times, the survival grids; then step adaptation and the speed integral on
# the realistic plant
for d in pinv qp-unilateral/daqp qp-pyramid/daqp; do
    for s in 0 0.1 0.2 0.3; do
        run "paper_driven_${d//\//_}_$s" driven-walk --conditions paper --duration 25 \
            --distributor "$d" --set push_offset_s=$s
        run "paper_speed_${d//\//_}_$s" speed-walk --conditions paper --distributor "$d" \
            --set push_offset_s=$s
    done
done
# the QP's moment scale (the length weighing moment against force errors) over the four shifts
for l in 0.5 0.8 1.0 2.0 10; do
    for s in 0 0.1 0.2 0.3; do
        run "paper_driven_unilateral_l${l}_$s" driven-walk --conditions paper --duration 25 \
            --distributor qp-unilateral/daqp --distributor-option moment_scale_m=$l \
            --set push_offset_s=$s
    done
done
qpforce push-study --scenario driven-walk --set pushes=none --conditions paper \
    --distributors pinv,qp-unilateral/daqp --forces 500,1000,1500 \
    --push-times 5.0,5.1,5.2,5.3 --settle 3 --jobs 2 --out "$OUT/push_grid_paper_driven" | tail -9
qpforce push-study --scenario speed-walk --set pushes=none --conditions paper \
    --set speed_gain_Ns_per_m=200 --set speed_integral_gain_N_per_m=0 \
    --distributors pinv --forces 500,1000,1500 \
    --push-times 4.0,4.1,4.2,4.3 --settle 3 --jobs 2 --out "$OUT/push_grid_paper_speed" | tail -5
qpforce push-study --scenario driven-walk --set pushes=none --set swc.placement=capture-point \
    --set com_height_m=0.8 \
    --distributors pinv --directions 4 --forces 1000 --push-times 5.0,5.1,5.2,5.3 --settle 3 \
    --jobs 2 --out "$OUT/push_grid_capture_point" | tail -3
for ki in 100 200; do
    for cond in paper realistic; do
        for s in 0 0.1 0.2 0.3; do
            run "speed_integral_${ki}_${cond}_$s" speed-walk --conditions "$cond" \
                --set speed_integral_gain_N_per_m=$ki --set speed_gain_Ns_per_m=200 \
                --set push_offset_s=$s --set com_height_m=0.8
        done
    done
done
# the speed loop with a stiffer proportional and an integral term (docs/walking.md)
for s in 0 0.1 0.2 0.3; do
    for cond in paper realistic; do
        run "speed_pi_${cond}_$s" speed-walk --conditions "$cond" --set speed_gain_Ns_per_m=300 \
            --set speed_integral_gain_N_per_m=200 --set push_offset_s=$s --set com_height_m=0.8
    done
done
qpforce push-study --scenario speed-walk --set pushes=none --set speed_gain_Ns_per_m=300 \
    --set speed_integral_gain_N_per_m=200 --set com_height_m=0.8 --distributors pinv --forces 500,1000,1500 \
    --push-times 4.0,4.1,4.2,4.3 --settle 3 --jobs 2 --out "$OUT/push_grid_speed_pi" | tail -5
