# One image with all three binaries; docker-compose.yml picks the role by command.
# Build from the repository root: docker build -f deploy/Dockerfile -t swarm .
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --workspace --bins \
 && mkdir /out \
 && cp target/release/swarm target/release/world-service target/release/robot-agent /out/

FROM debian:bookworm-slim
COPY --from=build /out/ /usr/local/bin/
# Logs go to stderr; RUST_LOG=debug for more.
ENV RUST_LOG=info
CMD ["swarm", "--help"]
