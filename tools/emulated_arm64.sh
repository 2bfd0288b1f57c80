#!/usr/bin/env bash
# Replicate 0 of both data sets on arm64, emulated, against the committed replicates.csv: writes bench/arm64.md.
#
# A Debian bookworm arm64 root file system (debootstrap) is run by qemu-user; the pinned wheels for Linux
# aarch64 are fetched on the host (pip download) and installed there offline; the committed tree (git archive
# HEAD) is copied in, and replicate 0 of each data set runs under each OpenBLAS kernel in KERNELS ("" is
# the one OpenBLAS picks for qemu's CPU). Each statistic is written as replicates.csv writes it (%.6g) and
# compared with the committed line: the same text, the same at the shown precision (tests/precision.py), or
# not. As root, on Debian; the first run takes about an hour (the root file system, 450 MB of wheels, the
# install under emulation), each kernel about five minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SYSROOT=${SYSROOT:-/tmp/vlmm-arm64}
KERNELS=${KERNELS:-" NEOVERSEN1"}

if ! command -v qemu-aarch64-static >/dev/null || ! command -v debootstrap >/dev/null; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-user-static debootstrap binfmt-support >/dev/null
fi
mountpoint -q /proc/sys/fs/binfmt_misc || mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc
update-binfmts --enable qemu-aarch64 >/dev/null 2>&1 || true
if [ ! -x "$SYSROOT/usr/bin/python3" ]; then
    debootstrap --arch=arm64 --include=python3,python3-venv,python3-pip,libgomp1,ca-certificates bookworm \
        "$SYSROOT" http://deb.debian.org/debian
fi
cp /etc/resolv.conf "$SYSROOT/etc/resolv.conf"
# /proc and the host's /dev are mounted into the root file system while it runs, and unmounted whatever happens,
# so that removing $SYSROOT afterwards can never reach the host's devices.
trap 'umount "$SYSROOT/dev" 2>/dev/null || true; umount "$SYSROOT/proc" 2>/dev/null || true' EXIT
mountpoint -q "$SYSROOT/proc" || mount -t proc proc "$SYSROOT/proc"
mountpoint -q "$SYSROOT/dev" || mount --bind /dev "$SYSROOT/dev"

# The pins, without ezc3d (no wheel for Linux aarch64: requirements.txt leaves it out there).
if [ ! -x "$SYSROOT/opt/venv/bin/python" ]; then
    grep -vE '^#|^$|^ezc3d' requirements.txt > "$SYSROOT/root/requirements.txt"
    platforms=()
    for p in 2_36 2_34 2_31 2_28 2_27 2_26 2_24 2_17; do platforms+=(--platform "manylinux_${p}_aarch64"); done
    python3 -m pip download -q --only-binary=:all: "${platforms[@]}" --platform manylinux2014_aarch64 \
        --platform linux_aarch64 --python-version 3.11 --implementation cp \
        -r "$SYSROOT/root/requirements.txt" -d "$SYSROOT/root/wheels"
    chroot "$SYSROOT" /usr/bin/env -i PATH=/usr/bin:/bin HOME=/root /bin/bash -c \
        "python3 -m venv /opt/venv && /opt/venv/bin/pip install -q --no-index --find-links /root/wheels -r /root/requirements.txt"
fi

rm -rf "$SYSROOT/root/vlmm" && mkdir -p "$SYSROOT/root/vlmm"
git archive HEAD | tar -x -C "$SYSROOT/root/vlmm"
cat > "$SYSROOT/root/replicate_zero.py" <<'PY'
import json, platform, sys, time
sys.path[:0] = ["/root/vlmm", "/root/vlmm/tests"]
import numpy as np
import precision
import threadpoolctl
from vlmm.study import claims
lines = open("/root/vlmm/figures/replicates.csv").read().splitlines()
out = dict(machine=platform.machine(), kernel=threadpoolctl.threadpool_info()[0].get("architecture", ""))
for name in ("silhouette", "markers"):
    started = time.time()
    fresh = claims.replicate(name, 0)
    stored = {line.split(",")[2]: line for line in lines if line.startswith(f"{name},0,")}
    counts = dict(statistics=len(fresh), same_text=0, same_at_shown_precision=0, different=[])
    for k, v in fresh.items():
        line = f"{name},0,{k},{'' if np.isnan(v) else f'{v:.6g}'}"
        if line == stored[k]:
            counts["same_text"] += 1
        elif precision.equal_at_shown_precision(stored[k], line):
            counts["same_at_shown_precision"] += 1
        else:
            counts["different"].append(f"{k}: {stored[k].split(',')[3]} -> {line.split(',')[3]}")
    out[name] = dict(counts, seconds=round(time.time() - started))
print(json.dumps(out))
PY

commit=$(git rev-parse --short HEAD)
{
    echo "Replicate 0 of both data sets on Linux arm64, emulated (qemu-user, Debian bookworm arm64, the pinned wheels),"
    echo "against the committed \`figures/replicates.csv\` of $commit (\`tools/emulated_arm64.sh\`):"
    echo
    echo "| OpenBLAS kernel | data set | statistics | the same text | the same at the shown precision | different |"
    echo "|---|---|---|---|---|---|"
} > bench/arm64.md.tmp
for kernel in $KERNELS ""; do
    result=$(chroot "$SYSROOT" /usr/bin/env -i PATH=/usr/bin:/bin HOME=/root OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        PYTHONHASHSEED=0 MPLBACKEND=Agg NUMBA_CACHE_DIR=/tmp/numba ${kernel:+OPENBLAS_CORETYPE=$kernel} \
        /opt/venv/bin/python /root/replicate_zero.py)
    python3 - "$result" >> bench/arm64.md.tmp <<'PY'
import json, sys
r = json.loads(sys.argv[1])
for name in ("silhouette", "markers"):
    c = r[name]
    different = "; ".join(c["different"]) or "0"
    print(f"| {r['kernel']} | {name} | {c['statistics']} | {c['same_text']} | {c['same_at_shown_precision']} | {different} |")
PY
done
mv bench/arm64.md.tmp bench/arm64.md
echo "wrote bench/arm64.md"
