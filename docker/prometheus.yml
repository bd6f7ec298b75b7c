# Prometheus for docker/compose.yaml: the server's /metrics every 5 s.
global:
  scrape_interval: 5s
scrape_configs:
  - job_name: stylemotion
    static_configs:
      - targets: ["stylemotion:9464"]
