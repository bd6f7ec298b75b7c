# StyleMotion server image. It runs the same setup script as CI and the README, with
# -march=native off so the image runs on any x86-64 host.
#
#   docker build -f docker/Dockerfile -t stylemotion .
#   docker run --rm -p 127.0.0.1:50051:50051 -p 127.0.0.1:9464:9464 stylemotion
#   (9464: GET /metrics, plain HTTP; the gRPC port is plaintext unless given TLS,
#   so publish to loopback, as here, unless the network is trusted)
#
# New models without a restart: mount a models directory over models/trained
# (-v "$PWD/models:/opt/stylemotion/models/trained"), copy a model into it and
# `docker kill -s HUP <container>`. TLS: mount the PEM files and give the
# server command after the image name (it replaces CMD) with
# --tls_cert_file=... --tls_key_file=... added (README, "TLS"); renewed files in
# the mount are taken on the same `docker kill -s HUP`.
FROM debian:12
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/stylemotion
COPY . .
RUN STYLEMOTION_NATIVE=OFF bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*
EXPOSE 50051 9464
# Beyond a private network, mount a tokens file and pass --auth_tokens_file=FILE
# instead of --allow_unauthenticated (docs/OPERATIONS.md).
CMD ["build/server/stylemotion-server", "--address=0.0.0.0:50051", "--models_dir=models/trained", \
     "--allow_unauthenticated", \
     "--metrics_address=0.0.0.0:9464"]
