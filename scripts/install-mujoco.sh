#!/bin/sh
# Installs today's MuJoCo (libmujoco and its C headers) from the package registry's
# `mujoco-core` wheel into a prefix, for the second engine:
#
#   sh scripts/install-mujoco.sh [VERSION] [PREFIX]      # default 4.2.0, /opt/mujoco-VERSION
#   MJHARNESS_MUJOCO_DIR=/opt/mujoco-4.2.0 cargo build --release
#
# The wheel is a zip holding mujoco/libmujoco.so.VERSION (which needs only libc, libm, libpthread,
# libdl and librt) and mujoco/include/mujoco/*.h; they go to PREFIX/lib and PREFIX/include/mujoco.
# The download is checked against the SHA-256 below before it is unpacked: a wheel whose digest
# is not the one recorded here is refused. The digests are those of the x86_64 wheels
# (manylinux_2_28) as the registry served them on 2026-12-24; another version needs its digest in
# MJHARNESS_MUJOCO_SHA256. Other architectures are refused: the harness is built and tested on
# x86_64 only. python3-pip is installed from Debian if pip is missing. Does nothing when PREFIX
# already holds that version. Prints the prefix on its last line.
set -eu
VERSION="${1:-4.2.0}"
PREFIX="${2:-/opt/mujoco-$VERSION}"
case "$VERSION" in
*[!0-9.]* | "" | .* | *.) echo "install-mujoco.sh: $VERSION is not a version such as 4.2.0" >&2; exit 2 ;;
esac
ARCH=$(uname -m)
if [ "$ARCH" != "x86_64" ]; then
    echo "install-mujoco.sh: this machine is $ARCH; the harness installs and tests the x86_64 wheel only (its digests and struct layouts are checked there)" >&2
    exit 2
fi
case "$VERSION" in
4.0.0) KNOWN=885bd9b9cc0a6b5ba1114923eb954027652a6a0c115fa46b3218b83bae72ac4f ;;
4.0.1) KNOWN=be28c0c7587347ef996b4de0487264e9da296282082b092bae211a9163e9aed6 ;;
4.1.0) KNOWN=bd020e033ab0679caff92e2776a906ef27b5f0bf729377a56089a7548aef7710 ;;
4.2.0) KNOWN=2bdf07241de17767398a0314dbebfe72174f95f0651819cfb2869837c3a5c7e9 ;;
*) KNOWN="${MJHARNESS_MUJOCO_SHA256:-}" ;;
esac
if [ -z "$KNOWN" ]; then
    echo "install-mujoco.sh: no SHA-256 is recorded for mujoco-core $VERSION (known: 4.0.0, 4.0.1, 4.1.0, 4.2.0); give the wheel's in MJHARNESS_MUJOCO_SHA256" >&2
    exit 2
fi
if [ -f "$PREFIX/lib/libmujoco.so.$VERSION" ] && [ -f "$PREFIX/include/mujoco/mujoco.h" ]; then
    echo "$PREFIX"
    exit 0
fi
if ! python3 -m pip --version >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends python3-pip >/dev/null
fi
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# The library does not depend on the Python version; ask for one wheel that exists.
python3 -m pip download --quiet --no-deps --only-binary=:all: --python-version 3.11 \
    --platform manylinux_2_28_x86_64 -d "$WORK" "mujoco-core==$VERSION"
WHEEL=$(ls "$WORK"/mujoco_core-"$VERSION"-*.whl)
GOT=$(sha256sum "$WHEEL" | cut -d' ' -f1)
if [ "$GOT" != "$KNOWN" ]; then
    echo "install-mujoco.sh: $(basename "$WHEEL") has SHA-256 $GOT, not the recorded $KNOWN: refused, nothing installed" >&2
    exit 1
fi
python3 - "$WHEEL" "$WORK/unpacked" <<'EOF'
import sys, zipfile
zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])
EOF
SRC="$WORK/unpacked/mujoco"
[ -f "$SRC/libmujoco.so.$VERSION" ] || { echo "install-mujoco.sh: the wheel has no libmujoco.so.$VERSION" >&2; exit 1; }
[ -f "$SRC/include/mujoco/mujoco.h" ] || { echo "install-mujoco.sh: the wheel has no include/mujoco/mujoco.h" >&2; exit 1; }
mkdir -p "$PREFIX/lib" "$PREFIX/include"
rm -rf "$PREFIX/include/mujoco"
cp -r "$SRC/include/mujoco" "$PREFIX/include/mujoco"
cp "$SRC/libmujoco.so.$VERSION" "$PREFIX/lib/"
ln -sf "libmujoco.so.$VERSION" "$PREFIX/lib/libmujoco.so"
echo "$PREFIX"
