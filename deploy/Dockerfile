# The simgrasp image for Kubernetes (deploy/k8s): the release binary, the pinned libtorch 2.11.0
# (from the PyPI torch wheel, as scripts/setup.sh installs it), Mesa's lavapipe for headless
# rendering, and the scene library and robots. Build from the project root:
#
#   docker build -f deploy/Dockerfile -t simgrasp:0.1.0 .
#
# Documented, not built in CI: base images cannot be fetched on the CI machines (they reach only
# package registries). The manifests it runs under are checked by scripts/k8s-check.

FROM rust:1-bookworm AS build
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      g++ python3 python3-pip mesa-vulkan-drivers \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# scripts/setup.sh puts libtorch into .deps/ and links .libtorch to it; the binary's rpath points
# there, so the same folder layout is kept in the runtime image.
RUN bash scripts/setup.sh && cargo build --release --locked --bin simgrasp

FROM debian:bookworm-slim
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      mesa-vulkan-drivers libgomp1 ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/simgrasp
COPY --from=build /src/.deps ./.deps
COPY --from=build /src/.libtorch ./.libtorch
COPY --from=build /src/target/release/simgrasp ./target/release/simgrasp
COPY scenes ./scenes
COPY robots ./robots
COPY models ./models
# lavapipe wants a private runtime folder; simgrasp makes one when this is unset, but a fixed one
# keeps read-only root file systems working.
ENV XDG_RUNTIME_DIR=/tmp PATH=/opt/simgrasp/target/release:$PATH
ENTRYPOINT ["simgrasp"]
