#!/usr/bin/env bash
# Checks what can be checked of deploy/ on this machine: the example configs parse (the
# binaries' own --check-config), the systemd units have what they need (and pass
# systemd-analyze verify when it is installed), the Kubernetes manifests are valid YAML with
# the fields they need, and the Dockerfile builds from Debian 12 packages.
# Usage: deploy/check.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
fail() { echo "deploy/check.sh: $*" >&2; exit 1; }

"$build/server/oldex-server" --config deploy/server/oldex-server.txtpb --check-config
for f in deploy/robotd/*.yaml; do "$build/robotd/oldex-robotd" run --config "$f" --check-config; done
k8s_config=$(mktemp)
trap 'rm -f "$k8s_config"' EXIT
python3 - "$k8s_config" <<'PY'
import sys, yaml
docs = list(yaml.safe_load_all(open("deploy/k8s/oldex-server.yaml")))
kinds = {d["kind"]: d for d in docs}
for k in ("ConfigMap", "PersistentVolumeClaim", "Deployment", "Service"):
    assert k in kinds, f"k8s: no {k}"
for d in docs:
    assert d.get("apiVersion") and d.get("metadata", {}).get("name"), f"k8s: {d.get('kind')} lacks apiVersion/name"
dep = kinds["Deployment"]["spec"]
assert dep["replicas"] == 1 and dep["strategy"]["type"] == "Recreate", "k8s: one writer on the store"
c = dep["template"]["spec"]["containers"][0]
for probe in ("readinessProbe", "livenessProbe", "startupProbe"):
    assert "grpc" in c[probe], f"k8s: {probe} must use gRPC health"
mounts = {m["mountPath"] for m in c["volumeMounts"]}
assert "/var/lib/oldex" in mounts, "k8s: the store needs its volume"
assert "--data-dir" in c["args"] and "/var/lib/oldex" in c["args"], "k8s: data dir"
svc = kinds["Service"]["spec"]
assert svc["selector"] == dep["selector"]["matchLabels"], "k8s: the Service selects the pods"
open(sys.argv[1], "w").write(kinds["ConfigMap"]["data"]["server.txtpb"])
print("k8s manifests: valid,", ", ".join(kinds))
PY
"$build/server/oldex-server" --config "$k8s_config" --check-config

python3 - "$k8s_config" <<'PY'
import sys, yaml
docs = list(yaml.safe_load_all(open("deploy/k8s/oldex-replicated.yaml")))
kinds = {}
for d in docs:
    assert d.get("apiVersion") and d.get("metadata", {}).get("name"), f"k8s: {d.get('kind')} lacks apiVersion/name"
    kinds.setdefault(d["kind"], []).append(d)
sts = kinds["StatefulSet"][0]["spec"]
assert sts["replicas"] >= 2, "k8s replicated: several servers"
c = sts["template"]["spec"]["containers"][0]
args = c["args"]
assert "--advertise" in args and "$(POD_NAME)" in args[args.index("--advertise") + 1], "k8s replicated: each pod advertises its own name"
headless = [s for s in kinds["Service"] if s["spec"].get("clusterIP") == "None"]
assert headless and headless[0]["metadata"]["name"] == sts["serviceName"], "k8s replicated: a headless Service for the pods' names"
for probe in ("readinessProbe", "livenessProbe", "startupProbe"):
    assert "grpc" in c[probe], f"k8s replicated: {probe} must use gRPC health"
assert any(e["name"] == "PGPASSWORD" and "secretKeyRef" in e["valueFrom"] for e in c["env"]), "k8s replicated: the password from a Secret"
config = kinds["ConfigMap"][0]["data"]["server.txtpb"]
assert "store:" in config and "postgresql://" in config, "k8s replicated: the store is PostgreSQL"
open(sys.argv[1], "w").write(config)
envoy = yaml.safe_load(open("deploy/envoy/envoy.yaml"))
cluster = envoy["static_resources"]["clusters"][0]
assert cluster["lb_policy"] == "RING_HASH", "envoy: ring hash"
route = envoy["static_resources"]["listeners"][0]["filter_chains"][0]["filters"][0]["typed_config"]["route_config"]["virtual_hosts"][0]["routes"][0]["route"]
assert route["hash_policy"][0]["header"]["header_name"] == "oldex-session", "envoy: hash on the session header"
assert route["cluster"] == cluster["name"], "envoy: the route goes to the servers"
print("k8s replicated manifests and envoy config: valid")
PY
"$build/server/oldex-server" --config "$k8s_config" --check-config

for unit in deploy/systemd/*.service; do
  for key in ExecStart= Restart= DynamicUser=yes NoNewPrivileges=yes ProtectSystem=strict; do
    grep -q "^$key" "$unit" || fail "$unit: no $key"
  done
  if command -v systemd-analyze >/dev/null; then
    # verify wants the binaries where the unit says; check the unit's syntax with ours.
    tmp=$(mktemp -d)
    sed "s|/usr/local/bin/oldex-server|$(realpath "$build/server/oldex-server")|g; s|/usr/local/bin/oldex-robotd|$(realpath "$build/robotd/oldex-robotd")|g" \
      "$unit" >"$tmp/$(basename "$unit" | sed 's/@\.service/@test.service/')"
    out=$(systemd-analyze verify "$tmp"/*.service 2>&1 | grep -v -e 'Failed to prepare filename' -e 'Cannot add dependency job' -e 'Unit .* not found' -e '^$' || true)
    rm -rf "$tmp"
    [ -z "$out" ] || fail "$unit: systemd-analyze verify: $out"
  fi
  echo "$unit: ok"
done

grep -q '^FROM debian:12 AS build' deploy/docker/Dockerfile || fail "Dockerfile: build on debian:12"
grep -q 'deploy/install-deps.sh' deploy/docker/Dockerfile || fail "Dockerfile: install Debian packages with deploy/install-deps.sh"
echo "deploy: all checks passed"
