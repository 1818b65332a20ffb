# One image with all five binaries (swarm-ros2-bridge for robots that keep DDS) and the provisioned face models and image pool;
# docker-compose.yml picks the role by command.
# Build from the repository root: docker build -f deploy/Dockerfile -t swarm .
FROM rust:1-bookworm AS build
WORKDIR /src
RUN apt-get update && apt-get install -y --no-install-recommends npm python3-pip cmake libclang-dev \
 && rm -rf /var/lib/apt/lists/*
COPY . .
ENV SWARM_MODELS_DIR=/models
RUN cargo build --release --workspace --bins \
 && mkdir /out \
 && cp target/release/swarm target/release/world-service target/release/robot-agent \
       target/release/face-service target/release/swarm-ros2-bridge /out/ \
 && /out/swarm models fetch

FROM debian:bookworm-slim
COPY --from=build /out/ /usr/local/bin/
COPY --from=build /models /models
ENV SWARM_MODELS_DIR=/models
# Logs go to stderr; RUST_LOG=debug for more.
ENV RUST_LOG=info
CMD ["swarm", "--help"]
