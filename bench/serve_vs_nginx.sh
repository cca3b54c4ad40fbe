#!/usr/bin/env bash
# `wrk` against `tempomesh serve` and against Debian's nginx serving the same package, one
# after the other in one run, on loopback: requests per second on segment GETs, latency
# percentiles, errors, and the server's resident memory sampled through the run.
# Usage: bench/serve_vs_nginx.sh PACKAGE_DIR [SECONDS] [CONNECTIONS] [BUILD_DIR]
#   (needs Debian's wrk and nginx-light; PACKAGE_DIR from `tempomesh package`)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pkg=$(cd "${1:?usage: serve_vs_nginx.sh PACKAGE_DIR [SECONDS] [CONNECTIONS] [BUILD_DIR]}" && pwd)
seconds=${2:-60}
connections=${3:-64}
build=${4:-$root/build}
tm=$build/apps/tempomesh/tempomesh
command -v wrk >/dev/null || { echo "wrk not installed (apt-get install wrk)" >&2; exit 1; }
nginx=$(command -v nginx || echo /usr/sbin/nginx)
[ -x "$nginx" ] || { echo "nginx not installed (apt-get install nginx-light)" >&2; exit 1; }
[ -f "$pkg/manifest.json" ] || { echo "$pkg: no manifest.json" >&2; exit 1; }
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# Every segment of every rendition, requested in turn by each connection.
python3 - "$pkg/manifest.json" >"$tmp/segments.lua" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1]))
urls = []
for r in m["renditions"]:
    for s in r["segments"]:
        for kind in ("geometry", "texture"):
            if kind in s:
                urls.append("/" + s[kind]["url"])
print("local urls = {" + ",".join('"%s"' % u for u in urls) + "}")
print("""local i = 0
request = function()
  i = i % #urls + 1
  return wrk.format("GET", urls[i])
end
done = function(summary, latency, requests)
  io.write(string.format("RESULT requests=%d seconds=%.2f rps=%.1f errors=%d status_errors=%d timeouts=%d p50_ms=%.3f p90_ms=%.3f p99_ms=%.3f max_ms=%.3f bytes=%d\\n",
    summary.requests, summary.duration / 1e6, summary.requests / (summary.duration / 1e6),
    summary.errors.connect + summary.errors.read + summary.errors.write, summary.errors.status,
    summary.errors.timeout, latency:percentile(50) / 1e3, latency:percentile(90) / 1e3,
    latency:percentile(99) / 1e3, latency.max / 1e3, summary.bytes))
end""")
print("-- %d segment files" % len(urls), file=sys.stderr)
EOF

# Resident memory of a process in KiB, sampled every 5 s into a file until it ends.
sample_rss() {
  local pid=$1 out=$2
  while kill -0 "$pid" 2>/dev/null; do
    awk '/^VmRSS/ {print $2}' "/proc/$pid/status" >>"$out" 2>/dev/null || true
    sleep 5
  done
}

run_wrk() {  # name port pid
  local name=$1 port=$2 pid=$3
  # Warm the page cache and the server (one pass over the files).
  wrk -t2 -c"$connections" -d3s -s "$tmp/segments.lua" "http://127.0.0.1:$port" >/dev/null
  : >"$tmp/$name.rss"
  sample_rss "$pid" "$tmp/$name.rss" &
  local sampler=$!
  wrk -t2 -c"$connections" -d"${seconds}s" --timeout 10s -s "$tmp/segments.lua" "http://127.0.0.1:$port" >"$tmp/$name.wrk"
  kill "$sampler" 2>/dev/null || true
  local result rss
  result=$(sed -n 's/^RESULT //p' "$tmp/$name.wrk")
  rss=$(paste -sd' ' "$tmp/$name.rss")
  echo "$name $result"
  echo "$name rss_kib_every_5s: $rss"
}

measure() {  # name port pid: once the server answers, wrk against it, then stop it
  local name=$1 port=$2 pid=$3
  for _ in $(seq 50); do curl -sf -o /dev/null "http://127.0.0.1:$port/manifest.json" 2>/dev/null && break; sleep 0.1; done
  run_wrk "$name" "$port" "$pid"
  kill "$pid"
  wait "$pid" 2>/dev/null || true
}

# tempomesh serve, its access log off (as nginx's below).
port=$(free_port)
"$tm" serve "$pkg" --port "$port" -q 2>"$tmp/serve.log" &
serve_pid=$!
pids+=("$serve_pid")
measure tempomesh "$port" "$serve_pid"

# nginx: its Debian defaults for static files (sendfile, one worker per core), no access log.
port=$(free_port)
mkdir -p "$tmp/nginx"
cat >"$tmp/nginx/nginx.conf" <<EOF
worker_processes auto;
pid $tmp/nginx/nginx.pid;
error_log $tmp/nginx/error.log;
daemon off;
events { worker_connections 1024; }
http {
  include /etc/nginx/mime.types;
  sendfile on;
  tcp_nopush on;
  keepalive_timeout 65;
  access_log off;
  client_body_temp_path $tmp/nginx/body;
  proxy_temp_path $tmp/nginx/proxy;
  fastcgi_temp_path $tmp/nginx/fastcgi;
  uwsgi_temp_path $tmp/nginx/uwsgi;
  scgi_temp_path $tmp/nginx/scgi;
  server {
    listen 127.0.0.1:$port;
    root $pkg;
  }
}
EOF
"$nginx" -c "$tmp/nginx/nginx.conf" -p "$tmp/nginx" &
nginx_pid=$!
pids+=("$nginx_pid")
measure nginx "$port" "$nginx_pid"
