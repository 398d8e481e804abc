#!/bin/bash
# Runs a tiny grid through a real single-node Slurm (Debian's slurm-wlm: munged, slurmctld, slurmd on this
# machine) and checks the merged report: `ltc-bench slurm` writes the array script, `sbatch` runs one array task
# per cell, `ltc-bench report` merges them. Needs root and Debian's packages; installs slurm-wlm if absent.
#   scripts/slurm_check.sh <path to ltc-bench>
set -euo pipefail
BIN=$(realpath "$1")
HERE=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d /tmp/ltc-slurm.XXXXXX)
if ! command -v slurmctld >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q slurm-wlm >/dev/null || { apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm >/dev/null; }
fi
HOST=$(hostname)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=ltc
SlurmctldHost=$HOST
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmUser=root
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
JobAcctGatherType=jobacct_gather/none
NodeName=$HOST CPUs=$(nproc) RealMemory=2000 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
[ -f /etc/munge/munge.key ] || /usr/sbin/mungekey -c
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
pgrep -x munged >/dev/null || su -s /bin/sh munge -c /usr/sbin/munged
pgrep -x slurmctld >/dev/null || slurmctld
pgrep -x slurmd >/dev/null || slurmd
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 1; done
cat > "$WORK/grid.toml" <<GRID
[grid]
name = "slurm_tiny"
tasks = ["pendulum"]
seeds = [0, 1]
[[grid.variants]]
name = "ppo"
config = "$HERE/configs/smoke.toml"
[[grid.variants]]
name = "ppo_clip01"
config = "$HERE/configs/smoke.toml"
set = ["algo.ppo.clip_eps=0.1"]
GRID
cd "$WORK"
"$BIN" slurm grid.toml --out "$WORK/out" --time 00:10:00
JOB=$(sbatch --parsable "$WORK/out/slurm_tiny/slurm.sh")
echo "submitted array job $JOB"
for _ in $(seq 300); do
  [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] || { echo "array job $JOB still queued or running after 300 s"; squeue; exit 1; }
"$BIN" report "$WORK/out/slurm_tiny" > "$WORK/report.md"
FINISHED=$(grep -c ',finished,' "$WORK/out/slurm_tiny/summary.csv" || true)
if [ "$FINISHED" != 4 ]; then
  echo "expected 4 finished cells, got $FINISHED"; cat "$WORK/out/slurm_tiny/summary.csv"
  cat "$WORK"/out/slurm_tiny/logs/* || true; exit 1
fi
grep -q '| pendulum | ppo | 2 |' "$WORK/report.md" && grep -q '| pendulum | ppo_clip01 | 2 |' "$WORK/report.md"
echo "slurm check ok: 4 array tasks finished, report merged ($WORK/report.md)"
