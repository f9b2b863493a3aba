# An image with pathwave and lavapipe (Vulkan on the CPU); on GPU nodes the NVIDIA container
# toolkit adds the driver's Vulkan ICD. Build from the repository root:
#   docker build -f deploy/k8s/Dockerfile -t pathwave .
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --bin pathwave

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/pathwave /usr/local/bin/pathwave
COPY --from=build /src/scenes /scenes
ENTRYPOINT ["pathwave"]
