#!/usr/bin/env bash
# slurm-up.sh - start a one-node SLURM cluster on this machine (Debian 12, root, no systemd).
#
# Idempotent: installs Debian's slurm-wlm + munge when missing, writes a munge key if there is none,
# writes /etc/slurm/slurm.conf, starts munged, slurmctld and slurmd as daemons (PID files under /run)
# and waits until the node is idle. If everything already runs with the same config and the node is
# up, it exits 0 at once. Stop everything with scripts/slurm-down.sh.
#
# Accounting is OFF (AccountingStorageType=accounting_storage/none, no slurmdbd, no MariaDB).
# sacct therefore does not work, and snakemake-executor-plugin-slurm MUST be told to poll with squeue
# and to submit without an account, or it waits forever without a message:
#
#   snakemake --executor slurm --jobs 4 \
#     --default-resources slurm_partition=local mem_mb=100 runtime=10 \
#     --slurm-status-command squeue --slurm-no-account \
#     --slurm-init-seconds-before-status-checks 10
#
# The plugin silently falls back to sacct unless MinJobAge (300 here) >= 3 x the first-check delay,
# so keep --slurm-init-seconds-before-status-checks <= 100. Do not set a slurm_account resource
# (the plugin would check it with sacctmgr/sshare, which need accounting). In plugin 2.8.0
# --slurm-no-account is accepted but unused (it still prints "trying to guess" warnings, harmless).
# Always run snakemake under `timeout -k 30 300 ...`: a plain SIGTERM makes a stuck snakemake
# "exit after finishing currently running jobs", i.e. wait on forever. See docs/slurm-local.md.
#
# Environment knobs (all optional):
#   SLURM_UP_TIMEOUT   seconds to wait for the node to become idle (default 120)
#   SLURM_MEM_PERCENT  share of `slurmd -C` RealMemory given to SLURM (default 90)
set -euo pipefail

WAIT_S=${SLURM_UP_TIMEOUT:-120}
MEM_PCT=${SLURM_MEM_PERCENT:-90}
CONF=/etc/slurm/slurm.conf
RUN_SLURM=/run/slurm
RUN_MUNGE=/run/munge
CTLD_PID=$RUN_SLURM/slurmctld.pid
SLURMD_PID=$RUN_SLURM/slurmd.pid
MUNGE_PID=$RUN_MUNGE/munged.pid
STATE_DIR=/var/lib/slurm/slurmctld
SPOOL_DIR=/var/lib/slurm/slurmd
LOG_DIR=/var/log/slurm
POLICY=/usr/sbin/policy-rc.d
T0=$(date +%s.%N)

log() { printf 'slurm-up: %s\n' "$*" >&2; }
die() {
    printf 'slurm-up: ERROR: %s\n' "$*" >&2
    for f in "$LOG_DIR/slurmctld.log" "$LOG_DIR/slurmd.log" /var/log/munge/munged.log; do
        [[ -s $f ]] && { printf -- '--- last lines of %s ---\n' "$f" >&2; tail -n 15 "$f" >&2; }
    done
    exit 1
}
elapsed() { awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }

[[ $(id -u) -eq 0 ]] || die "must run as root"

# pid_alive PIDFILE: true when the file names a live process.
pid_alive() {
    local pid
    [[ -r $1 ]] || return 1
    pid=$(tr -dc '0-9' <"$1")
    [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null
}

# node_state: state of our node as sinfo prints it (e.g. idle, mixed, drained, down*), or empty.
node_state() {
    timeout 10 sinfo -h -N -n "$NODE" -o '%T' 2>/dev/null | head -n1 | tr -d ' ' || true
}
node_usable() { [[ $(node_state) =~ ^(idle|mixed|allocated|completing)$ ]]; }

# ---------------------------------------------------------------- packages
need_install=()
for pair in slurmctld:slurmctld slurmd:slurmd sinfo:slurm-client munged:munge; do
    command -v "${pair%%:*}" >/dev/null 2>&1 || need_install+=("${pair#*:}")
done
if ((${#need_install[@]})); then
    log "installing slurm-wlm munge (missing: ${need_install[*]})"
    export DEBIAN_FRONTEND=noninteractive
    APT=(apt-get -y -q -o DPkg::Lock::Timeout=120 -o Dpkg::Options::=--force-confdef
         -o Dpkg::Options::=--force-confold)
    # Keep package scripts from starting daemons (no systemd here): a policy-rc.d that exits 101.
    # If one exists (e.g. Docker's), it is kept as it is when it already exits 101, else set aside
    # and put back afterwards.
    policy_backup=""
    policy_ours=0
    if [[ -e $POLICY ]]; then
        if ! grep -qx 'exit 101' "$POLICY"; then
            policy_backup=$(mktemp /usr/sbin/policy-rc.d.slurm-up.XXXXXX)
            cp -p "$POLICY" "$policy_backup"
            policy_ours=1
        fi
    else
        policy_ours=1
    fi
    restore_policy() {
        if ((policy_ours)); then
            if [[ -n $policy_backup ]]; then mv -f "$policy_backup" "$POLICY"; else rm -f "$POLICY"; fi
        fi
    }
    trap restore_policy EXIT
    if ((policy_ours)); then
        printf '#!/bin/sh\n# temporary, written by slurm-up.sh\nexit 101\n' >"$POLICY"
        chmod 0755 "$POLICY"
    fi
    pkgs=(slurm-wlm munge)
    # apt-get update only when the lists do not know the packages or a download fails (stale lists).
    if ! apt-cache show slurm-wlm munge >/dev/null 2>&1 \
        || [[ -z $(apt-cache policy slurm-wlm | awk '/Candidate:/ && $2 != "(none)"{print $2}') ]]; then
        log "apt lists lack slurm-wlm: apt-get update"
        timeout 300 "${APT[@]}" update >/dev/null || die "apt-get update failed"
    fi
    if ! timeout 600 "${APT[@]}" install --no-install-recommends "${pkgs[@]}" >/tmp/slurm-up-apt.log 2>&1; then
        log "install failed, retrying after apt-get update"
        timeout 300 "${APT[@]}" update >/dev/null || die "apt-get update failed"
        timeout 600 "${APT[@]}" install --no-install-recommends "${pkgs[@]}" >/tmp/slurm-up-apt.log 2>&1 \
            || { tail -n 20 /tmp/slurm-up-apt.log >&2; die "apt-get install ${pkgs[*]} failed"; }
    fi
    restore_policy
    trap - EXIT
    log "packages installed after $(elapsed) s"
fi
for b in slurmctld slurmd sinfo scontrol munged; do
    command -v "$b" >/dev/null 2>&1 || die "$b not found after install"
done
getent passwd slurm >/dev/null || die "user slurm missing (slurm packages should create it)"
getent passwd munge >/dev/null || die "user munge missing (munge package should create it)"

# ---------------------------------------------------------------- config
NODE=$(hostname -s)
# First line of `slurmd -C`: NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ...
hw=$(timeout 30 slurmd -C 2>/dev/null | head -n1) || die "slurmd -C failed"
[[ $hw == NodeName=* ]] || die "unexpected slurmd -C output: $hw"
hwval() { sed -n "s/.*\b$1=\([0-9]*\).*/\1/p" <<<"$hw"; }
CPUS=$(hwval CPUs) BOARDS=$(hwval Boards) SPB=$(hwval SocketsPerBoard)
CPS=$(hwval CoresPerSocket) TPC=$(hwval ThreadsPerCore) MEM=$(hwval RealMemory)
[[ -n $CPUS && -n $MEM ]] || die "cannot parse slurmd -C output: $hw"
MEM=$((MEM * MEM_PCT / 100))

# Bind the daemons (and srun) to loopback instead of 0.0.0.0 when the host name resolves to
# 127.0.0.1 (as on these machines); otherwise keep SLURM's default wildcard bind.
COMM_PARAMS=""
if [[ $(getent ahostsv4 "$NODE" 2>/dev/null | awk 'NR==1{print $1}') == 127.0.0.1 ]]; then
    COMM_PARAMS="CommunicationParameters=NoCtldInAddrAny,NoInAddrAny"
fi

new_conf=$(cat <<EOF
# Written by scripts/slurm-up.sh - one-node test cluster, accounting off.
ClusterName=local
SlurmctldHost=${NODE}(127.0.0.1)
SlurmUser=slurm
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
${COMM_PARAMS}
CryptoType=crypto/munge
StateSaveLocation=$STATE_DIR
SlurmdSpoolDir=$SPOOL_DIR
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# squeue must still see finished jobs when snakemake polls (plugin needs >= 3 x first-check delay).
MinJobAge=300
ReturnToService=2
SlurmctldTimeout=60
SlurmdTimeout=120
InactiveLimit=0
KillWait=10
Waittime=0
NodeName=${NODE} NodeAddr=127.0.0.1 CPUs=${CPUS} Boards=${BOARDS:-1} SocketsPerBoard=${SPB:-1} CoresPerSocket=${CPS:-$CPUS} ThreadsPerCore=${TPC:-1} RealMemory=${MEM} State=UNKNOWN
PartitionName=local Nodes=${NODE} Default=YES MaxTime=INFINITE State=UP
EOF
)

conf_changed=0
if [[ ! -f $CONF ]] || [[ $(cat "$CONF") != "$new_conf" ]]; then conf_changed=1; fi

# ---------------------------------------------------------------- fast path
if ((!conf_changed)) && pid_alive "$MUNGE_PID" && pid_alive "$CTLD_PID" && pid_alive "$SLURMD_PID" \
    && node_usable; then
    log "already running, node $NODE is $(node_state) ($(elapsed) s)"
    exit 0
fi

if ((conf_changed)); then
    if pid_alive "$CTLD_PID" || pid_alive "$SLURMD_PID"; then
        log "slurm.conf changes: stopping the running daemons first"
        bash "$(dirname "$0")/slurm-down.sh" || die "slurm-down.sh failed"
    fi
    mkdir -p /etc/slurm
    [[ -f $CONF ]] && cp -p "$CONF" "$CONF.bak"
    printf '%s\n' "$new_conf" >"$CONF.tmp" && chmod 0644 "$CONF.tmp" && mv -f "$CONF.tmp" "$CONF"
    log "wrote $CONF (node $NODE: CPUs=$CPUS RealMemory=$MEM)"
fi

# ---------------------------------------------------------------- munge
install -d -m 0755 -o munge -g munge "$RUN_MUNGE"
install -d -m 0700 -o munge -g munge /etc/munge /var/lib/munge /var/log/munge
if [[ ! -s /etc/munge/munge.key ]]; then
    log "writing a fresh munge key"
    if command -v mungekey >/dev/null 2>&1; then
        rm -f /etc/munge/munge.key
        mungekey --create --keyfile=/etc/munge/munge.key
    else
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key

if ! pid_alive "$MUNGE_PID"; then
    rm -f "$MUNGE_PID"
    log "starting munged"
    # munged daemonizes itself and writes $MUNGE_PID; run it as the munge user like Debian does.
    setsid runuser -u munge -- /usr/sbin/munged </dev/null >/dev/null 2>&1 || die "munged failed to start"
fi
for _ in $(seq 50); do
    timeout 5 munge -n 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1 && break
    sleep 0.2
done
timeout 5 munge -n 2>/dev/null | timeout 5 unmunge >/dev/null 2>&1 || die "munge does not work (munge -n | unmunge)"

# ---------------------------------------------------------------- slurm daemons
install -d -m 0755 -o slurm -g slurm "$RUN_SLURM" "$STATE_DIR" "$LOG_DIR"
install -d -m 0755 -o root -g root "$SPOOL_DIR"

if ! pid_alive "$CTLD_PID"; then
    rm -f "$CTLD_PID"
    log "starting slurmctld"
    setsid /usr/sbin/slurmctld </dev/null >/dev/null 2>&1 || die "slurmctld failed to start"
fi
slurmd_started=0
if ! pid_alive "$SLURMD_PID"; then
    rm -f "$SLURMD_PID"
    slurmd_started=$(($(date +%s) - 1))
    log "starting slurmd"
    setsid /usr/sbin/slurmd </dev/null >/dev/null 2>&1 || die "slurmd failed to start"
fi

# The daemons fork into the background before they write their PID files: give them a moment.
for _ in $(seq 100); do
    pid_alive "$CTLD_PID" && pid_alive "$SLURMD_PID" && break
    sleep 0.1
done

# ---------------------------------------------------------------- wait for an idle node
# slurmctld restores the node's last state from $STATE_DIR, so right after a restart sinfo may say
# "idle" before the new slurmd has registered: when slurmd was started here, also wait until the
# controller reports a SlurmdStartTime from this start.
slurmd_registered() {
    ((slurmd_started)) || return 0
    local t
    t=$(timeout 10 scontrol show node "$NODE" -o 2>/dev/null | tr ' ' '\n' | sed -n 's/^SlurmdStartTime=//p')
    [[ -n $t && $t != None ]] || return 1
    t=$(date -d "$t" +%s 2>/dev/null) || return 1
    ((t >= slurmd_started))
}
deadline=$(($(date +%s) + WAIT_S))
state=""
while :; do
    pid_alive "$CTLD_PID" || die "slurmctld is not running (see $LOG_DIR/slurmctld.log)"
    pid_alive "$SLURMD_PID" || die "slurmd is not running (see $LOG_DIR/slurmd.log)"
    state=$(node_state)
    case $state in
        idle | mixed | allocated | completing) slurmd_registered && break ;;
        inval*) die "node $NODE registered as invalid (hardware differs from slurm.conf? see $LOG_DIR/slurmctld.log)" ;;
        drain* | down* | fail* | *drain)
            log "node $NODE is '$state': resuming it"
            timeout 10 scontrol update nodename="$NODE" state=resume 2>&1 | sed 's/^/slurm-up:   /' >&2 || true
            ;;
    esac
    (($(date +%s) < deadline)) || die "node $NODE not idle after ${WAIT_S} s (state: '${state:-no answer}')"
    sleep 1
done
log "node $NODE is $state after $(elapsed) s"
