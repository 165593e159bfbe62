#!/usr/bin/env bash
# Runs scripts/cluster/sem_array.sbatch through a real single-node Slurm (docs/scale.md), so the
# job-array example is known to work: installs Debian's slurm-wlm and munge, writes a minimal
# slurm.conf for this host, starts munged, slurmctld and slurmd, plans the Bilbao DSM in 4 tiles,
# submits the array (sbatch --wait), mosaics it and compares the COG with the one-process cube's;
# stops the daemons it started at the end. Needs root. Not part of CI (it starts system daemons).
#   bash bench/slurm_check.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(cd "${1:-build}" && pwd)
umbra=$build/umbra
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge
fi
work=$(mktemp -d /tmp/umbra_slurm.XXXX)
host=$(hostname -s)
mkdir -p "$work/state" "$work/spool" "$work/log"
cat >"$work/slurm.conf" <<CONF
ClusterName=umbra
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
NodeName=$host CPUs=$(nproc) RealMemory=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512)) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
started_munge=0
stop() {
  [ "$started_munge" = 1 ] && pkill -x munged 2>/dev/null || true
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
  sleep 1
  rm -rf "$work"
}
trap stop EXIT
if ! pgrep -x munged >/dev/null; then
  mkdir -p /run/munge && chown munge: /run/munge 2>/dev/null || true
  runuser -u munge -- munged || munged --force
  started_munge=1
fi
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break; sleep 1; done
sinfo
dsm=data/bilbao/BDSM.tif
settings=(--all --azimuth-step 10 --max-distance 300)
"$umbra" -q sem "$dsm" "${settings[@]}" -o "$work/one.tif"
"$umbra" -q sem "$dsm" "${settings[@]}" --plan "$work/plan.json" --tiles 4
UMBRA=$umbra sbatch --wait --array=0-3 --cpus-per-task=1 --mem=500M \
  --output="$work/log/sem-%A_%a.log" scripts/cluster/sem_array.sbatch "$work/plan.json" "$work/tiles"
"$umbra" -q mosaic "$work/plan.json" -o "$work/m.tif" --tiles-dir "$work/tiles"
"$umbra" -q convert "$work/one.tif" "$work/one_cog.tif" --cog
if cmp -s "$work/m.tif" "$work/one_cog.tif"; then
  echo "slurm: 4 array tasks, mosaic COG byte-identical to the one-process cube's"
else
  echo "slurm: the mosaic differs from the one-process cube" >&2
  exit 1
fi
