#!/bin/sh
# Remakes stopped.h5 with an older chute binary ($1: a build of main at 26de8f9): the scene
# interrupted at t = 0.8, a checkpoint inside the averaging window whose 15 completed blocks
# are float64 (tests/dem/test_run_file_size.cpp resumes it with this build).
set -e
bin=${1:?usage: make.sh CHUTE_BINARY}
cd "$(dirname "$0")"
rm -f stopped.h5 stopped.xmf
"$bin" dem run scene.toml -o stopped.h5 --quiet --stop-after 0.8
rm -f stopped.xmf
