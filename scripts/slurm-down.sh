#!/usr/bin/env bash
# slurm-down.sh - stop the one-node SLURM cluster started by scripts/slurm-up.sh.
#
# Stops slurmd, slurmctld and munged strictly through their PID files
# (/run/slurm/slurmd.pid, /run/slurm/slurmctld.pid, /run/munge/munged.pid), never by process name:
# SIGTERM, wait (bounded), then SIGKILL as a last resort. A PID file whose process is gone, or whose
# PID now belongs to another program, is removed without signalling anything.
# Exits 0 when nothing was running. Knob: SLURM_DOWN_TIMEOUT (seconds per daemon, default 30).
set -uo pipefail

WAIT_S=${SLURM_DOWN_TIMEOUT:-30}
rc=0
log() { printf 'slurm-down: %s\n' "$*" >&2; }

[[ $(id -u) -eq 0 ]] || { log "ERROR: must run as root"; exit 1; }

# stop_pidfile FILE EXPECTED_EXE_BASENAME
stop_pidfile() {
    local file=$1 want=$2 pid exe base i
    [[ -e $file ]] || return 0
    pid=$(tr -dc '0-9' <"$file")
    if [[ -z $pid ]] || ! kill -0 "$pid" 2>/dev/null; then
        log "$want: not running (stale $file removed)"
        rm -f "$file"
        return 0
    fi
    # Guard against a recycled PID: only signal the program the PID file was written by.
    # Debian installs the daemons as alternatives (/usr/sbin/slurmctld -> slurmctld-wlm), and an
    # upgraded binary shows as "... (deleted)", so accept "NAME" and "NAME-*".
    exe=$(readlink "/proc/$pid/exe" 2>/dev/null || true)
    base=${exe##*/}
    base=${base% (deleted)}
    if [[ $base != "$want" && $base != "$want"-* ]]; then
        log "$want: PID $pid from $file is '${exe:-?}', not $want: leaving it alone, removing $file"
        rm -f "$file"
        return 0
    fi
    log "$want: stopping PID $pid"
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < WAIT_S * 5; i++)); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.2
    done
    if kill -0 "$pid" 2>/dev/null; then
        log "$want: PID $pid still alive after ${WAIT_S} s, sending SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
        for ((i = 0; i < 50; i++)); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.2
        done
    fi
    if kill -0 "$pid" 2>/dev/null; then
        log "ERROR: $want PID $pid would not die"
        rc=1
    else
        rm -f "$file"
        log "$want: stopped"
    fi
}

# slurmd first (it ends job steps), then the controller, then munge which both use.
stop_pidfile /run/slurm/slurmd.pid slurmd
stop_pidfile /run/slurm/slurmctld.pid slurmctld
stop_pidfile /run/munge/munged.pid munged
exit $rc
