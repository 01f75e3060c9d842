#!/usr/bin/env bash
# A viewer session that exercises its threads: mouse drags (the interface, the render thread and
# its reduced frames), a scene change during a drag (a preset built on the worker while frames
# render), a clip-object drag, and a quit while a full frame renders. Run under Xvfb with the
# binary given; exit 0 only when the viewer exits 0 within its time. scripts/sanitize.sh runs it
# with the AddressSanitizer and ThreadSanitizer builds, where any report fails the viewer.
#
#   bash tests/viewer/threads-session.sh BUILD/bin/volclip OUTDIR
#
# VOLCLIP_SESSION_PRELOAD, when set, is the viewer's LD_PRELOAD alone (the sanitizer runtime and
# Mesa's driver for an ASan build), not that of the shell and Xvfb around it.
set -euo pipefail
binary=$(realpath "$1")
out=$2
mkdir -p "$out"
cd "$out"
cat >session.txt <<'SCRIPT'
frames 5
mouse-drag view 200,0 1.5 nowait
preset hippocampi-probe
mouse-drag view 100,0 1.0
mouse-drag view 60,40 1.0 ctrl nowait
frames 20
mouse-drag tf-point:1 30,-20 1.0
orbit 30 0
mouse-drag view 120,0 1.0 nowait
frames 4
quit
SCRIPT
status=0
env -u DISPLAY timeout 600 xvfb-run -a -s '-screen 0 1280x800x24' \
    env ${VOLCLIP_SESSION_PRELOAD:+LD_PRELOAD="$VOLCLIP_SESSION_PRELOAD"} "$binary" view \
    --preset left-hemisphere-cut --size 320x320 --script session.txt --stats stats.json \
    >viewer.out 2>viewer.err || status=$?
if [ "$status" -ne 0 ]; then
    echo "threads-session: the viewer exited with $status"
    cat viewer.err
    exit 1
fi
echo "threads-session: $(grep -o '"t_ms"' stats.json | wc -l) interface frames"
