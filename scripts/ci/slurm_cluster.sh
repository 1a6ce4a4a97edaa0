#!/usr/bin/env bash
# A single-node SLURM cluster with accounting on this machine, for the SLURM executor test (issue 17).
#
#   scripts/ci/slurm_cluster.sh up      install what is missing (apt-get, as root), start munge, MariaDB,
#                                       slurmdbd, slurmctld and slurmd; partition "compute" sized to the machine
#   scripts/ci/slurm_cluster.sh down    stop exactly the daemons "up" started (in reverse order)
#   scripts/ci/slurm_cluster.sh status  the daemons, sinfo and the accounting cluster
#
# Idempotent: "up" on a running cluster starts nothing; "down" without "up" does nothing. The cluster's state
# lives under $NEOFLYBY_SLURM_DIR (default /tmp/neoflyby-slurm): the MariaDB data directory (TCP
# 127.0.0.1:$NEOFLYBY_SLURM_DB_PORT), spools, logs and the list of started daemons. slurm.conf and
# slurmdbd.conf go to the default place, /etc/slurm, because the executor's job steps drop SLURM_CONF from
# their environment (snakemake-executor-plugin-slurm-jobstep removes every SLURM_* variable it does not
# know); "up" refuses to overwrite a slurm.conf it did not write, and "down" removes the two files again.
set -euo pipefail

STATE=${NEOFLYBY_SLURM_DIR:-/tmp/neoflyby-slurm}
DB_PORT=${NEOFLYBY_SLURM_DB_PORT:-3307}
CLUSTER=neoflyby
ACCOUNT=neoflyby
PACKAGES=(munge mariadb-server slurm-wlm slurmdbd)
STARTED="$STATE/started"          # one line per daemon we started: name pidfile
ETC=/etc/slurm
MARK="# written by scripts/ci/slurm_cluster.sh"

log() { echo "slurm_cluster: $*" >&2; }
die() { log "error: $*"; exit 1; }

install_missing() {
    local missing=()
    for p in "${PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "packages missing (${missing[*]}) and not root: install them with apt-get"
    log "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

running() { ps -eo stat=,pid=,comm= | awk -v re="^($1)\$" '$1 !~ /^Z/ && $3 ~ re'; }   # live, not zombies

alive() { [ -f "$1" ] && kill -0 "$(cat "$1" 2>/dev/null)" 2>/dev/null; }

wait_for() {   # wait_for SECONDS DESCRIPTION COMMAND...
    local t=$1 what=$2; shift 2
    for _ in $(seq 1 "$((t * 4))"); do "$@" >/dev/null 2>&1 && return 0; sleep 0.25; done
    die "$what did not come up within $t s (logs in $STATE/log)"
}

start_munge() {
    if running munged | grep -q .; then
        log "munged already running (left alone)"; return
    fi
    [ -s /etc/munge/munge.key ] || { /usr/sbin/mungekey --create --force >/dev/null 2>&1 || \
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; }
    chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge && chown munge:munge /run/munge /var/log/munge /var/lib/munge
    runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/neoflyby-munged.pid
    wait_for 10 munged sh -c 'munge -n | unmunge'
    echo "munged /run/munge/neoflyby-munged.pid" >>"$STARTED"
}

start_mariadb() {
    local data="$STATE/mysql" run="$STATE/mysql-run"
    local pid="$run/mariadb.pid"
    if alive "$pid"; then return; fi
    mkdir -p "$run" && chown mysql:mysql "$run"      # socket, pid and log: written by the mysql user
    if [ ! -d "$data/mysql" ]; then
        mkdir -p "$data" && chown mysql:mysql "$data"
        mysql_install_db --user=mysql --datadir="$data" --auth-root-authentication-method=socket \
            --skip-test-db >"$STATE/log/mariadb-install.log" 2>&1 || die "mysql_install_db failed ($STATE/log)"
    fi
    runuser -u mysql -- /usr/sbin/mariadbd --datadir="$data" --socket="$run/mysql.sock" \
        --pid-file="$pid" --port="$DB_PORT" --bind-address=127.0.0.1 --log-error="$run/mariadb.log" \
        --innodb-buffer-pool-size=64M </dev/null >/dev/null 2>&1 &
    wait_for 60 MariaDB mysql --socket="$run/mysql.sock" -u root -e "SELECT 1"
    echo "mariadbd $pid" >>"$STARTED"
    mysql --socket="$run/mysql.sock" -u root <<SQL
CREATE DATABASE IF NOT EXISTS slurm_acct_db;
CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY 'neoflyby-slurm';
CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY 'neoflyby-slurm';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';
FLUSH PRIVILEGES;
SQL
}

write_conf() {
    local host cpus mem
    host=$(hostname -s)
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)   # MiB, 10 % left to the system
    mkdir -p "$STATE/ctld" "$STATE/d" "$ETC"
    for f in slurm.conf slurmdbd.conf; do
        if [ -e "$ETC/$f" ] && ! head -1 "$ETC/$f" | grep -qF "$MARK"; then
            die "$ETC/$f exists and was not written by this script (a site configuration?); not touching it"
        fi
    done
    cat >"$ETC/slurm.conf" <<CONF
$MARK; single node, accounting through slurmdbd
ClusterName=$CLUSTER
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$STATE/run/slurmctld.pid
SlurmdPidFile=$STATE/run/slurmd.pid
SlurmctldLogFile=$STATE/log/slurmctld.log
SlurmdLogFile=$STATE/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStorageEnforce=associations
AccountingStoreFlags=job_comment
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=30
JobCompType=jobcomp/none
MinJobAge=600
SchedulerParameters=batch_sched_delay=1
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=compute Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    cat >"$ETC/slurmdbd.conf" <<CONF
$MARK
AuthType=auth/munge
DbdHost=localhost
DbdPort=6819
SlurmUser=root
LogFile=$STATE/log/slurmdbd.log
PidFile=$STATE/run/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$DB_PORT
StorageUser=slurm
StoragePass=neoflyby-slurm
StorageLoc=slurm_acct_db
CONF
    chmod 600 "$ETC/slurmdbd.conf"
}

start_daemon() {   # start_daemon NAME PIDFILE READY-COMMAND...
    local name=$1 pid=$2; shift 2
    if alive "$pid"; then return; fi
    "/usr/sbin/$name" >"$STATE/log/$name.stdout" 2>&1 || die "$name did not start (see $STATE/log/$name.log)"
    wait_for 60 "$name" "$@"
    echo "$name $pid" >>"$STARTED"
}

up() {
    install_missing
    mkdir -p "$STATE/run" "$STATE/log"
    touch "$STARTED"
    unset SLURM_CONF
    start_munge
    start_mariadb
    write_conf
    start_daemon slurmdbd "$STATE/run/slurmdbd.pid" sacctmgr -n list cluster
    sacctmgr -i -Q add cluster "$CLUSTER" >/dev/null 2>&1 || true
    start_daemon slurmctld "$STATE/run/slurmctld.pid" scontrol ping
    start_daemon slurmd "$STATE/run/slurmd.pid" sh -c "sinfo -h -o %t | grep -Eq '^(idle|mix|alloc)'"
    sacctmgr -i -Q add account "$ACCOUNT" Cluster="$CLUSTER" Description=neoflyby Organization=neoflyby \
        >/dev/null 2>&1 || true
    sacctmgr -i -Q add user "$(id -un)" Account="$ACCOUNT" Cluster="$CLUSTER" >/dev/null 2>&1 || true
    wait_for 30 "the accounting association" sh -c "sacctmgr -n -P list assoc user=$(id -un) format=account | grep -q $ACCOUNT"
    log "up: partition compute, $(sinfo -h -o '%c CPUs, %m MB' | head -1), account $ACCOUNT"
}

down() {
    [ -f "$STARTED" ] || { log "nothing started here"; return 0; }
    tac "$STARTED" | while read -r name pid; do
        if alive "$pid"; then
            kill "$(cat "$pid")"
            for _ in $(seq 1 80); do alive "$pid" || break; sleep 0.25; done
            alive "$pid" && kill -9 "$(cat "$pid" 2>/dev/null)" 2>/dev/null
            log "stopped $name"
        fi
        rm -f "$pid"
    done
    rm -f "$STARTED"
    for f in slurm.conf slurmdbd.conf; do
        [ -e "$ETC/$f" ] && head -1 "$ETC/$f" | grep -qF "$MARK" && rm -f "$ETC/$f"
    done
    local left
    left=$(running 'slurmctld|slurmd|slurmdbd|mariadbd|munged' || true)
    [ -z "$left" ] || log "still running (not started here): $left"
}

status() {
    [ -f "$STARTED" ] && while read -r name pid; do
        if alive "$pid"; then echo "$name running (pid $(cat "$pid"))"; else echo "$name not running"; fi
    done <"$STARTED"
    sinfo 2>/dev/null || true
    sacctmgr -n list cluster format=cluster 2>/dev/null || true
}

case "${1:-}" in
    up) up ;;
    down) down ;;
    status) status ;;
    *) echo "usage: $0 up|down|status" >&2; exit 2 ;;
esac
