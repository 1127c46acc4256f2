#!/usr/bin/env bash
# A throwaway PostgreSQL 15 server for measurements by hand (docs/results/fleet.md); the tests
# start their own (tests/support/postgres_server.h).
#   tools/scratch_postgres.sh start DIR [PORT]   initdb in DIR (once), start on 127.0.0.1:PORT
#                                                (default 55432), create database "orthonet",
#                                                print its orthonetd database URI
#   tools/scratch_postgres.sh stop DIR
# As root, the server runs as `nobody` (PostgreSQL refuses root); DIR must be reachable by it.
set -euo pipefail
bin=/usr/lib/postgresql/15/bin
[ -x "$bin/postgres" ] || { echo "no PostgreSQL 15 server: apt-get install postgresql-15" >&2; exit 1; }
cmd=${1:?start or stop}; dir=$(realpath -m "${2:?DIR}"); port=${3:-55432}
as_server() { if [ "$(id -u)" = 0 ]; then runuser -u nobody -- "$@"; else "$@"; fi; }
case "$cmd" in
  start)
    mkdir -p "$dir"
    [ "$(id -u)" = 0 ] && chown nobody "$dir"
    [ -f "$dir/PG_VERSION" ] || as_server "$bin/initdb" -D "$dir" -A trust -U orthonet -E UTF8 \
      --locale=C >/dev/null
    as_server "$bin/pg_ctl" -D "$dir" -l "$dir/postgres.log" -w \
      -o "-p $port -c listen_addresses=127.0.0.1 -c unix_socket_directories=$dir" start >/dev/null
    "$bin/psql" -h 127.0.0.1 -p "$port" -U orthonet -d postgres -Atqc \
      "SELECT 1 FROM pg_database WHERE datname = 'orthonet'" | grep -q 1 ||
      "$bin/createdb" -h 127.0.0.1 -p "$port" -U orthonet orthonet
    echo "postgresql://orthonet@127.0.0.1:$port/orthonet"
    ;;
  stop) as_server "$bin/pg_ctl" -D "$dir" -m fast -w stop >/dev/null ;;
  *) echo "start or stop" >&2; exit 2 ;;
esac
