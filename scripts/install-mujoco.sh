#!/bin/sh
# Installs today's MuJoCo (libmujoco and its C headers) from the package registry's
# `mujoco-core` wheel into a prefix, for the second engine:
#
#   sh scripts/install-mujoco.sh [VERSION] [PREFIX]      # default 4.1.0, /opt/mujoco-VERSION
#   MJHARNESS_MUJOCO_DIR=/opt/mujoco-4.1.0 cargo build --release
#
# The wheel is a zip holding mujoco/libmujoco.so.VERSION (which needs only libc, libm, libpthread,
# libdl and librt) and mujoco/include/mujoco/*.h; they go to PREFIX/lib and PREFIX/include/mujoco.
# python3-pip is installed from Debian if pip is missing. Does nothing when PREFIX already holds
# that version. Prints the prefix on its last line.
set -eu
VERSION="${1:-4.1.0}"
PREFIX="${2:-/opt/mujoco-$VERSION}"
case "$VERSION" in
*[!0-9.]* | "" | .* | *.) echo "install-mujoco.sh: $VERSION is not a version such as 4.1.0" >&2; exit 2 ;;
esac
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
