#!/usr/bin/python3
"""The deployment files checked against the real server (no Docker engine or
cluster runs here): docker/compose.yaml, docker/prometheus.yml, the Grafana
provisioning and dashboard, deploy/kubernetes/stylemotion.yaml.

  - every file parses (PyYAML, json), every file a compose service mounts or
    builds from exists, and the names that tie them together agree (the
    scrape target, the datasource uid, the dashboards path);
  - every flag the compose file and the Deployment pass is one the server
    binary has (its --helpfull), and the Deployment's arguments, with the
    Secret's tokens file, start a real server;
  - every metric the dashboard and the HPA query is in a real /metrics scrape
    (scraped with the Secret's bearer token);
  - the Deployment's probes are gRPC probes on its gRPC port, its termination
    grace covers the preStop pause, the drain and the shutdown grace, and the
    Service is headless and selects the pods.

  deploy_files_test.py SERVER_BINARY MODELS_DIR SOURCE_DIR WORK_DIR"""

import json
import os
import re
import subprocess
import sys
import time
import urllib.request

import yaml

server_bin, models_dir, source, work = sys.argv[1:5]
models_dir = os.environ.get("STYLEMOTION_MODELS_DIR", models_dir)
os.makedirs(work, exist_ok=True)
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


def load_yaml(path, multi=False):
    with open(os.path.join(source, path)) as f:
        return list(yaml.safe_load_all(f)) if multi else yaml.safe_load(f)


help_text = subprocess.run([server_bin, "--helpfull"], capture_output=True,
                           text=True).stdout + subprocess.run(
    [server_bin, "--helpfull"], capture_output=True, text=True).stderr
server_flags = set(re.findall(r"--([a-z_]+) \(", help_text))
check(len(server_flags) > 20, f"--helpfull listed {len(server_flags)} flags")


def check_flags(args, where):
    for arg in args:
        if arg.startswith("--"):
            name = arg[2:].split("=")[0]
            check(name in server_flags, f"{where}: --{name} is not a server flag")


# Compose, Prometheus, Grafana.
compose = load_yaml("docker/compose.yaml")
services = compose["services"]
for name in ["stylemotion", "prometheus", "grafana", "viewer"]:
    check(name in services, f"compose: no service {name}")
check(os.path.exists(os.path.join(source, compose["services"]["stylemotion"]
                                  ["build"]["dockerfile"])),
      "compose: the Dockerfile is missing")
server_command = services["stylemotion"]["command"]
check_flags(server_command[1:], "compose stylemotion")
check(any(a.startswith("--metrics_address=0.0.0.0:9464") for a in server_command),
      "compose: the server does not serve /metrics on 9464")
for service in services.values():
    for volume in service.get("volumes", []):
        host = volume.split(":")[0]
        check(os.path.exists(os.path.join(source, "docker", host)),
              f"compose: {host} is mounted but missing")
viewer_command = services["viewer"]["command"]
check(os.path.exists(os.path.join(source, viewer_command[1])),
      "compose: the viewer's bridge is missing")
check("--server=stylemotion:50051" in viewer_command,
      "compose: the viewer does not talk to the server service")
prometheus = load_yaml("docker/prometheus.yml")
targets = prometheus["scrape_configs"][0]["static_configs"][0]["targets"]
check(targets == ["stylemotion:9464"], f"prometheus: scrapes {targets}")
datasource = load_yaml(
    "docker/grafana/provisioning/datasources/prometheus.yaml")["datasources"][0]
check(datasource["url"] == "http://prometheus:9090",
      f"grafana: datasource url {datasource['url']}")
provider = load_yaml(
    "docker/grafana/provisioning/dashboards/stylemotion.yaml")["providers"][0]
mounts = [v.split(":")[1] for v in services["grafana"]["volumes"]]
check(provider["options"]["path"] in mounts,
      "grafana: the dashboards path is not the one compose mounts")
with open(os.path.join(source, "docker/grafana/dashboards/stylemotion.json")) as f:
    dashboard = json.load(f)
queried = set()
for panel in dashboard["panels"]:
    check(panel["datasource"]["uid"] == datasource["uid"],
          f"dashboard panel '{panel['title']}' uses another datasource")
    for target in panel["targets"]:
        queried.update(re.findall(r"stylemotion_[a-z_]+", target["expr"]))

# Kubernetes.
documents = {d["kind"]: d for d in load_yaml("deploy/kubernetes/stylemotion.yaml",
                                              multi=True)}
deployment = documents["Deployment"]
pod = deployment["spec"]["template"]
container = pod["spec"]["containers"][0]
args = container["args"]
check_flags(args, "Deployment")
ports = {p["name"]: p["containerPort"] for p in container["ports"]}
for probe in ["readinessProbe", "livenessProbe"]:
    check(container[probe].get("grpc", {}).get("port") == ports["grpc"],
          f"Deployment: {probe} is not a gRPC probe on the gRPC port")
flag = {a[2:].split("=")[0]: a.split("=", 1)[1] for a in args if "=" in a}
pre_stop = float(container["lifecycle"]["preStop"]["exec"]["command"][1])
needed = (pre_stop + float(flag.get("drain_seconds", 10)) +
          float(flag.get("shutdown_grace_seconds", 5)))  # the defaults
check(pod["spec"]["terminationGracePeriodSeconds"] >= needed,
      f"Deployment: termination grace under {needed} s")
service = documents["Service"]
check(service["spec"]["clusterIP"] == "None", "Service: not headless")
check(service["spec"]["selector"] == pod["metadata"]["labels"],
      "Service: does not select the pods")
hpa = documents["HorizontalPodAutoscaler"]
check(hpa["spec"]["scaleTargetRef"]["name"] == deployment["metadata"]["name"],
      "HPA: scales another Deployment")
queried.add(hpa["spec"]["metrics"][0]["pods"]["metric"]["name"])
secret = documents["Secret"]
mount = container["volumeMounts"][0]["mountPath"]
tokens_file = flag["auth_tokens_file"]
key = os.path.basename(tokens_file)
check(os.path.dirname(tokens_file) == mount and key in secret["stringData"],
      "Deployment: --auth_tokens_file is not the Secret's mounted file")

# The Deployment's arguments start a real server (addresses on loopback, the
# paths local); its /metrics has every metric queried.
with open(os.path.join(work, key), "w") as f:
    f.write(secret["stringData"][key])
token = secret["stringData"][key].split()[1]
local = []
for a in args:
    name = a[2:].split("=")[0]
    if name == "address":
        a = "--address=127.0.0.1:0"
    elif name == "metrics_address":
        a = "--metrics_address=127.0.0.1:0"
    elif name == "models_dir":
        a = f"--models_dir={models_dir}"
    elif name == "auth_tokens_file":
        a = f"--auth_tokens_file={os.path.join(work, key)}"
    local.append(a)
log_path = os.path.join(work, "server.log")
with open(log_path, "w") as log:
    server = subprocess.Popen([server_bin] + local, stdout=log, stderr=log)
try:
    metrics_port = None
    for _ in range(200):
        with open(log_path) as f:
            m = re.search(r"metrics on http://[^:]*:(\d+)/metrics", f.read())
        if m:
            metrics_port = m.group(1)
            break
        if server.poll() is not None:
            break
        time.sleep(0.1)
    check(metrics_port is not None,
          "the Deployment's arguments did not start a server: " + open(log_path).read())
    if metrics_port:
        request = urllib.request.Request(
            f"http://127.0.0.1:{metrics_port}/metrics",
            headers={"Authorization": f"Bearer {token}"})
        text = urllib.request.urlopen(request, timeout=10).read().decode()
        samples = {re.split(r"[{ ]", line)[0] for line in text.splitlines()
                   if line and not line.startswith("#")}
        for name in sorted(queried):
            check(name in samples, f"{name} is queried but not in /metrics")
        print(f"deploy files: {len(queried)} metrics queried, all in /metrics"
              if not failures else "")
finally:
    server.terminate()
    server.wait(timeout=30)

for failure in failures:
    print("FAIL", failure)
print(f"deploy files: {'all checks passed' if not failures else f'{len(failures)} failed'}")
sys.exit(1 if failures else 0)
