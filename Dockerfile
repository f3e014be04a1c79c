# cylstereo's batch runner: `docker run IMAGE INPUT… -o OUTROOT [--shard i/n] [-- STEREO OPTIONS]`.
# Renders on the node's GPU when the container sees one (NVIDIA: the container toolkit mounts
# the driver's Vulkan ICD, asked for by NVIDIA_DRIVER_CAPABILITIES=graphics below), otherwise on
# Mesa's lavapipe (software Vulkan, installed here).
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin cylstereo

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/cylstereo /usr/local/bin/cylstereo
ENV NVIDIA_VISIBLE_DEVICES=all \
    NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics
ENTRYPOINT ["cylstereo", "batch"]
