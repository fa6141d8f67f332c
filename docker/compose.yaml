# docker/compose.yaml: pocketd with TLS, a bearer token, Prometheus metrics
# and its health check, and a one-shot client that runs an example job
# against it once it is healthy and writes the toolpaths into docker/out/
# (JSON lines, an SVG picture, a G-code program).
#
#   mkdir -p docker/out
#   POCKET_UID=$(id -u) POCKET_GID=$(id -g) docker compose -f docker/compose.yaml up --build
#   curl -s http://127.0.0.1:9090/metrics
#   docker compose -f docker/compose.yaml down      # add -v to drop the certificates
#
# The certificates and the token are made when the stack starts, by the
# one-shot `certs` service (docker/make-dev-certs.sh, the Dockerfile's certs
# stage) into the `certs` volume; nothing secret is in the repository. They
# are development certificates (their own CA, names pocketd, localhost and
# 127.0.0.1): a client on the host uses
#   docker compose -f docker/compose.yaml cp pocketd:/certs/ca.pem .
#   docker compose -f docker/compose.yaml cp pocketd:/certs/client.token .
#   pocket info --server 127.0.0.1:50051 --tls-ca ca.pem --token-file client.token
# The example runs as POCKET_UID:POCKET_GID (default the image's user 10001)
# so that it can write into the bind-mounted docker/out/.
# tests/deploy/manifests_test.py checks this file against pocketd's flags
# (every file a flag names is in a mounted volume, every listening port is
# published) and runs the certs script and both services' commands with the
# host's binaries.
name: pocketing

services:
  certs:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: certs
    image: pocketing/pocketd-certs:0.1.0
    # As root, to give the files to pocketd's user (10001).
    user: "0:0"
    command: ["/certs", "10001:10001"]
    volumes:
      - certs:/certs
    restart: "no"

  pocketd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: pocketing/pocketd:0.1.0
    depends_on:
      certs:
        condition: service_completed_successfully
    # Appended to the image's ENTRYPOINT (pocketd --listen 0.0.0.0:50051).
    command:
      - --workers=2
      - --queue=4
      - --max-grid-nodes=16777216
      - --grace=30
      - --tls-cert=/certs/server.pem
      - --tls-key=/certs/server.key
      - --auth-tokens=/certs/tokens
      - --metrics-listen=0.0.0.0:9090
      - --log-format=json
    volumes:
      - certs:/certs:ro
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9090:9090"
    # Health stays open to probes (no --auth-health), over TLS.
    healthcheck:
      test: ["CMD", "pocket", "health", "--server", "127.0.0.1:50051", "--tls-ca", "/certs/ca.pem",
             "--timeout", "3"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 5s
    # Longer than --grace: SIGTERM drains the accepted jobs first.
    stop_grace_period: 40s
    restart: unless-stopped

  example:
    image: pocketing/pocketd:0.1.0
    depends_on:
      pocketd:
        condition: service_healthy
    user: "${POCKET_UID:-10001}:${POCKET_GID:-10001}"
    entrypoint: ["pocket"]
    command:
      - generate
      - --server=pocketd:50051
      - --tls-ca=/certs/ca.pem
      - --token-file=/certs/client.token
      - --input=/examples/bracket.dxf
      - --tool-radius=3
      - --stepover=4
      - --output=/out/bracket.jsonl
      - --svg=/out/bracket.svg
      - --gcode=/out/bracket.nc
    volumes:
      - certs:/certs:ro
      - ../examples:/examples:ro
      - ./out:/out
    restart: "no"

volumes:
  certs:
