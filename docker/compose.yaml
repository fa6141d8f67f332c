# docker/compose.yaml: pocketd with its health check, and a one-shot client
# that runs an example job against it once it is healthy and writes the
# toolpaths into docker/out/ (JSON lines, an SVG picture, a G-code program).
#
#   mkdir -p docker/out
#   POCKET_UID=$(id -u) POCKET_GID=$(id -g) docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml down
#
# The example runs as POCKET_UID:POCKET_GID (default the image's user 10001)
# so that it can write into the bind-mounted docker/out/.
# tests/deploy/manifests_test.py checks this file against pocketd's flags and
# runs both services' commands with the host's binaries.
name: pocketing

services:
  pocketd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: pocketing/pocketd:0.1.0
    # Appended to the image's ENTRYPOINT (pocketd --listen 0.0.0.0:50051).
    command: ["--workers=2", "--queue=4", "--max-grid-nodes=16777216", "--grace=30"]
    ports:
      - "127.0.0.1:50051:50051"
    healthcheck:
      test: ["CMD", "pocket", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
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
      - --input=/examples/bracket.dxf
      - --tool-radius=3
      - --stepover=4
      - --output=/out/bracket.jsonl
      - --svg=/out/bracket.svg
      - --gcode=/out/bracket.nc
    volumes:
      - ../examples:/examples:ro
      - ./out:/out
    restart: "no"
