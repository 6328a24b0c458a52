# ddc-drive: one image with every node, the lifecycle manager, the launcher and the tools.
#   docker compose -f docker/compose.yaml build     (context: the project root, see compose.yaml)
#   docker build -f docker/Dockerfile -t ddc-drive:latest .
# Debian bookworm packages only; nothing else is downloaded.

# --- build: compile and install into /opt/ddc -------------------------------------------------
FROM debian:bookworm AS build
# The build packages of scripts/setup.sh (no test, bench, fuzz or plot packages).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config python3 \
      libfastrtps-dev libfastcdr-dev fastddsgen \
      libeigen3-dev libyaml-cpp-dev libzstd-dev zlib1g-dev libcli11-dev \
      libwebsocketpp-dev libasio-dev nlohmann-json3-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# -march of the project (x86-64-v3: AVX2 + FMA, see CMakeLists.txt); --build-arg DDC_MARCH= for
# the compiler's default ISA on older hosts.
ARG DDC_MARCH=x86-64-v3
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/opt/ddc \
      -DDDC_BUILD_TESTS=OFF -DDDC_BUILD_BENCHMARKS=OFF -DDDC_BUILD_FUZZERS=OFF -DDDC_CCACHE=OFF \
      -DDDC_MARCH="${DDC_MARCH}" \
 && cmake --build /build -j"$(nproc)" \
 && cmake --install /build --strip

# --- runtime: the installed tree and its shared libraries -------------------------------------
FROM debian:bookworm AS runtime
# libfastrtps2.9 brings libfastcdr1, libtinyxml2-9, libfoonathan-memory0.7.2, libssl3 and
# libsqlite3-0; fastdds-tools is the discovery server (fast-discovery-server, `fastdds discovery`).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libyaml-cpp0.7 fastdds-tools \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/ddc /opt/ddc
COPY docker/fastdds_udp.xml /opt/ddc/share/ddc/docker/fastdds_udp.xml
COPY docker/fastdds_secure.xml /opt/ddc/share/ddc/docker/fastdds_secure.xml
# Datasets and models live under /var/lib/ddc (named volumes in compose.yaml); the directories
# exist in the image, owned by the user, so fresh volumes start out writable by it.
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/ddc --shell /usr/sbin/nologin ddc \
 && mkdir -p /var/lib/ddc/datasets /var/lib/ddc/models \
 && chown -R ddc:ddc /var/lib/ddc
USER ddc
# Parameter files name config/… relative to the working directory, as from the project root.
WORKDIR /opt/ddc/share/ddc
ENV PATH=/opt/ddc/bin:${PATH} \
    DDC_EXEC_PATH=/opt/ddc/bin
CMD ["ddcctl", "--help"]
