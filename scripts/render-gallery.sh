#!/usr/bin/env bash
# Render a fixed gallery of pictures with a volclip binary, to compare two builds byte for byte
# (a refactor must leave every picture and every warning as it was):
#
#   bash scripts/render-gallery.sh OLD/build/bin/volclip /tmp/gallery-old
#   bash scripts/render-gallery.sh build/bin/volclip /tmp/gallery-new
#   diff -r /tmp/gallery-old /tmp/gallery-new && echo identical
#
# The gallery: the shipped presets, the README's commands, every clip technique in probe and cut
# (mesh, labels, shapes, planes, CSG), both compositors, tags, fading, MIP, the reference
# renderer, and the demo's pictures. Each picture's stderr is kept beside it (NAME.txt), with
# paths that name the output folder taken out. Needs mricron-data.
set -euo pipefail
binary=$(realpath "$1")
out=$2
T=/usr/share/mricron/templates
mkdir -p "$out"
cd "$out"

render() {
    local name=$1
    shift
    "$binary" render "$@" --output "$name.png" 2>"$name.txt" || echo "exit $?" >>"$name.txt"
    sed -i "s|$PWD/||g" "$name.txt"
}

for preset in hippocampi-probe left-hemisphere-cut frontal-lobe-cut hippocampi-focus-context; do
    render "preset-$preset" --preset "$preset" --size 256x256
done

# The README's commands (smaller).
render readme-cutaway --volume $T/ch2.nii.gz --clip-shape box:0,-130,0,100,100,100 \
    --azimuth -50 --elevation 25 --size 256x256
render readme-hippocampi --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --clip-labels 37,38 \
    --clip-mode probe --azimuth 60 --elevation 20 --size 256x256
render readme-kept --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --tags on --tag-labels 37,38 \
    --tag-unclipped 37,38 --clip-shape box:0,-130,-60,100,100,100 --azimuth -60 --elevation 20 \
    --size 256x256

# Every technique, probe and cut, with a label clip object and with a shape.
for technique in depth-single depth-pair depth-peel voxel-binary voxel-distance; do
    for mode in probe cut; do
        render "labels-$technique-$mode" --volume $T/ch2.nii.gz --labels $T/aal.nii.gz \
            --clip-labels 37,38 --clip-technique $technique --clip-mode $mode --azimuth 40 \
            --elevation 15 --size 160x160
        render "sphere-$technique-$mode" --volume $T/ch2.nii.gz \
            --clip-shape sphere:0,-20,10,45 --clip-technique $technique --clip-mode $mode \
            --azimuth -30 --size 160x160
    done
done
render csg --volume $T/ch2.nii.gz --clip-shape sphere:0,-20,10,45 \
    --clip-shape box:-10,-130,-80,100,100,100 --clip-op difference --size 160x160
render planes --volume $T/ch2.nii.gz --clip-plane 0,0,10,0,0,-1 --clip-plane 0,0,0,1,0,0 \
    --size 160x160
render cylinder --volume $T/ch2.nii.gz --clip-shape cylinder:0,-20,0,30,z --clip-mode cut \
    --size 160x160
render surface-overlay --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --clip-labels 37,38 \
    --clip-mode probe --clip-overlay translucent --clip-overlay-opacity 0.4 --size 160x160
render transformed --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --clip-labels 37,38 \
    --clip-translate 5,0,0 --clip-rotate 0,0,20 --clip-scale 1.2 --size 160x160

# Compositors, transfer functions, tags, fading, the reference.
for compositor in raycast slices; do
    render "compositor-$compositor" --volume $T/ch2.nii.gz --labels $T/aal.nii.gz \
        --clip-labels 37,38 --compositor $compositor --tags on --size 160x160
done
for tf in mr-default mr-brain mr-translucent mip; do
    render "tf-$tf" --volume $T/ch2.nii.gz --tf $tf --size 160x160
done
render tags-all --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --tags on --size 160x160
render fade --volume $T/ch2.nii.gz --labels $T/aal.nii.gz --fade-labels 37,38 --fade-width 6 \
    --fade-context 0.02 --size 160x160
render reference --volume $T/ch2.nii.gz --clip-shape sphere:0,-20,10,45 --renderer reference \
    --size 96x96
render phantom --size 128x128

# The demo's own pictures.
mkdir -p demo
(cd demo && env -u DISPLAY -u WAYLAND_DISPLAY "$binary" demo >/dev/null 2>demo.txt)
sed -i "s|$PWD/||g" demo/demo.txt
echo "gallery: $(ls ./*.png demo/out/*.png 2>/dev/null | wc -l) pictures in $out"
