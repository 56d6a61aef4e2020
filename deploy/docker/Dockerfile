# Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t mfprc .
# One image holds all three binaries: mfprc, mfprc-coordinator, mfprc-worker.
#
# Layers: `planner` reduces the workspace to a recipe (manifests + Cargo.lock), `build` compiles
# every dependency from that recipe alone (cargo-chef), then copies the source and compiles only
# the workspace crates. Editing a .rs file reuses the dependency layer; editing a Cargo.toml or
# Cargo.lock rebuilds it.
#
# Base images are pinned by version tag, not by digest: digests could not be read where this
# file was written (no registry access). To pin one, after `docker pull IMAGE` take
# `docker inspect --format '{{index .RepoDigests 0}}' IMAGE` and write `FROM IMAGE@sha256:...`.
# Both stages are Debian 12 "bookworm" (glibc 2.36): the binaries need the build's glibc or a
# newer one, and one image on every worker means one libm, which bit-identical runs rely on.
# Rust 1.95.0 is the toolchain the repository is tested with (rust-version = 1.90 is the minimum).

FROM rust:1.95.0-bookworm AS chef
RUN cargo install cargo-chef --locked --version 0.1.77
WORKDIR /src

FROM chef AS planner
COPY . .
RUN cargo chef prepare --recipe-path recipe.json

FROM chef AS build
COPY --from=planner /src/recipe.json recipe.json
# Dependencies only (the workspace crates are stubs here): cached until the recipe changes.
RUN cargo chef cook --release --locked --recipe-path recipe.json --package mfprc-cli --bins
# The full source, after the dependency layer.
COPY . .
RUN cargo build --release --locked --package mfprc-cli --bins

FROM debian:12.12-slim
RUN groupadd --system --gid 10001 mfprc \
    && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/mfprc --shell /usr/sbin/nologin mfprc \
    && mkdir -p /var/lib/mfprc && chown mfprc:mfprc /var/lib/mfprc && chmod 0700 /var/lib/mfprc
COPY --from=build /src/target/release/mfprc /src/target/release/mfprc-coordinator \
     /src/target/release/mfprc-worker /usr/local/bin/
COPY robots /usr/share/mfprc/robots
# Numeric, so Kubernetes' runAsNonRoot can check it.
USER 10001:10001
WORKDIR /var/lib/mfprc
ENV MFPRC_LOG_FORMAT=json
# 50051: gRPC (coordinator). 9090: Prometheus /metrics and /healthz, when --metrics-listen is given.
EXPOSE 50051 9090
ENTRYPOINT ["mfprc-coordinator"]
CMD ["--listen", "0.0.0.0:50051", "--database", "/var/lib/mfprc/coordinator.sqlite"]
