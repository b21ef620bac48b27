#!/usr/bin/env bash
# Render the README gallery: offscreen videos (MUJOCO_GL=egl) and a 4-frame strip of each.
set -euo pipefail
OUT="${1:-runs/gallery}"
mkdir -p "$OUT" docs/img
FFMPEG=$(python -c "import imageio_ffmpeg; print(imageio_ffmpeg.get_ffmpeg_exe())")
clip() {
    local name="$1"; shift
    qpforce run "$@" --quiet --out "$OUT/$name" --video "$OUT/$name.mp4" --video-size 480x360 \
        | head -1
    "$FFMPEG" -loglevel error -y -i "$OUT/$name.mp4" \
        -vf "select='not(mod(n\,45))',scale=240:-1,tile=4x1" -frames:v 1 "docs/img/$name.png"
}
clip video_squat_model1 squat --duration 6
clip video_squat_model2 squat --robot model2 --duration 6
clip video_table_lean table-lean --duration 6 --distributor qp-pyramid/daqp
clip video_squat_g1 squat --robot g1 --duration 6
cp "$OUT/video_squat_model1.mp4" docs/img/squat_model1.mp4
