# Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t mfprc .
# One image holds all three binaries: mfprc, mfprc-coordinator, mfprc-worker.
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin mfprc --bin mfprc-coordinator --bin mfprc-worker

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home /var/lib/mfprc mfprc \
    && mkdir -p /var/lib/mfprc && chown mfprc /var/lib/mfprc
COPY --from=build /src/target/release/mfprc /src/target/release/mfprc-coordinator \
     /src/target/release/mfprc-worker /usr/local/bin/
COPY robots /usr/share/mfprc/robots
USER mfprc
WORKDIR /var/lib/mfprc
ENV MFPRC_LOG_FORMAT=json
EXPOSE 50051
ENTRYPOINT ["mfprc-coordinator"]
CMD ["--listen", "0.0.0.0:50051", "--database", "/var/lib/mfprc/coordinator.sqlite"]
