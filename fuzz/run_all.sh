#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 1800), one after the
# other, from corpora seeded with fuzz/seeds and, where ../shared exists,
# the shared glTF sample assets. Needs the nightly toolchain and cargo-fuzz.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-1800}
mkdir -p corpus/ron_scene corpus/gltf_file corpus/image_bytes
cp -n seeds/ron_scene/*.ron corpus/ron_scene/
cp -n seeds/gltf_file/* corpus/gltf_file/
cp -n seeds/image_bytes/* corpus/image_bytes/
if [ -d ../../shared/assets/gltf ]; then
    find ../../shared/assets/gltf \( -name '*.glb' -o -path '*Embedded*' -name '*.gltf' \) \
        -size -300k -exec cp -n {} corpus/gltf_file/ \;
fi
for t in ron_scene gltf_file image_bytes; do
    dict=""
    timeout=10
    case $t in
        ron_scene) dict="-dict=dict/ron.dict" ;;
        # The shared assets reach 1M triangles: seconds each under ASan.
        gltf_file) dict="-dict=dict/gltf.dict"; timeout=60 ;;
    esac
    cargo +nightly fuzz run -O "$t" "corpus/$t" -- -max_total_time="$secs" -timeout="$timeout" -rss_limit_mb=4096 $dict
done
