# The server, Prometheus scraping it, Grafana with the StyleMotion dashboard, and the
# browser viewer:  docker compose -f docker/compose.yaml up --build
# Then: gRPC on localhost:50051, the viewer on http://localhost:8080/, Grafana on
# http://localhost:3000/ (admin/admin), Prometheus on http://localhost:9090/.
# Checked by tests/deploy/deploy_files_test.py (no Docker engine runs in CI).
name: stylemotion
services:
  stylemotion:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: stylemotion:latest
    command:
      - build/server/stylemotion-server
      - --address=0.0.0.0:50051
      - --models_dir=models/trained
      - --metrics_address=0.0.0.0:9464
      # Reachable from the host and the other containers only; mount a tokens file
      # and pass --auth_tokens_file instead beyond a private network.
      - --allow_unauthenticated
      - --drain_seconds=10
    ports:
      - "50051:50051"
    stop_grace_period: 20s  # drain (10 s) and shutdown grace (5 s)
  viewer:
    image: stylemotion:latest
    depends_on: [stylemotion]
    command: [node, viewer/bridge.js, --server=stylemotion:50051, --port=8080, --host=0.0.0.0]
    ports:
      - "8080:8080"
  prometheus:
    image: prom/prometheus:v2.48.0
    depends_on: [stylemotion]
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "9090:9090"
  grafana:
    image: grafana/grafana:10.2.2
    depends_on: [prometheus]
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/dashboards:/var/lib/grafana/dashboards:ro
    ports:
      - "3000:3000"
