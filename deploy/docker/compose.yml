# A coordinator and N workers on one host:
#   export MFPRC_TOKEN=$(openssl rand -hex 32)
#   docker compose -f deploy/docker/compose.yml up -d --scale worker=4
#   docker compose -f deploy/docker/compose.yml logs -f
# Submit from the host (the coordinator is published on 127.0.0.1 only):
#   mfprc submit --quick --coordinator http://127.0.0.1:50051 --watch
# Prometheus metrics of the coordinator: http://127.0.0.1:9090/metrics (drop --metrics-listen
# and the 9090 port line to turn them off).
# `docker compose stop` sends SIGTERM: workers hand back their jobs, the coordinator
# closes its database; `up` again resumes every unfinished run.
name: mfprc

services:
  coordinator:
    image: mfprc
    build:
      context: ../..
      dockerfile: deploy/docker/Dockerfile
    command: ["--listen", "0.0.0.0:50051", "--database", "/var/lib/mfprc/coordinator.sqlite",
              "--metrics-listen", "0.0.0.0:9090"]
    environment:
      MFPRC_TOKEN: ${MFPRC_TOKEN:?set MFPRC_TOKEN}
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9090:9090"
    volumes:
      - mfprc-data:/var/lib/mfprc
    stop_grace_period: 30s
    healthcheck:
      test: ["CMD", "mfprc", "health", "--coordinator", "http://127.0.0.1:50051"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

  worker:
    image: mfprc
    entrypoint: ["mfprc-worker"]
    command: ["--coordinator", "http://coordinator:50051", "--drain-timeout-s", "60"]
    environment:
      MFPRC_TOKEN: ${MFPRC_TOKEN:?set MFPRC_TOKEN}
    depends_on:
      coordinator:
        condition: service_healthy
    # Above --drain-timeout-s: running evaluations finish or are handed back before SIGKILL.
    stop_grace_period: 90s
    restart: unless-stopped

volumes:
  mfprc-data:
