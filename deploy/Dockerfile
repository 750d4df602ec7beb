# wavequad-server image. Build from the repository root:
#   docker build -f deploy/Dockerfile -t wavequad-server .
#
# Stage 1 installs exactly what deploy/install-deps.sh installs (the one
# package list of the project) and builds the release binaries. Stage 2 is
# bookworm-slim with only the shared libraries those binaries link
# (RUNTIME_PACKAGES; tests/queue/deploy_test.cpp checks it against `readelf`
# and `ldd` of the built binaries and against install-deps.sh).

FROM debian:bookworm AS build
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DWAVEQUAD_TESTS=OFF -DWAVEQUAD_BENCH=OFF \
 && cmake --build /build --target wavequad-server wavequad \
 && strip /build/server/wavequad-server /build/client/wavequad

FROM debian:bookworm-slim AS runtime
ARG RUNTIME_PACKAGES="libabsl20220623 libcholmod3 libdraco7 libfmt9 libgrpc++1.51 libgrpc29 libhiredis0.14 libopenmesh1 libpng16-16 libprotobuf32 libspdlog1.10 libumfpack5"
# OpenBLAS is loaded through libblas.so.3 (Debian's alternatives), not
# linked directly; CHOLMOD's supernodal factorization and UMFPACK run on it.
ARG BLAS_PACKAGES="libopenblas0-pthread"
RUN apt-get update \
 && apt-get install -y --no-install-recommends ${RUNTIME_PACKAGES} ${BLAS_PACKAGES} \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --system --gid 10001 wavequad \
 && useradd --system --uid 10001 --gid wavequad --no-create-home --shell /usr/sbin/nologin wavequad
COPY --from=build /build/server/wavequad-server /build/client/wavequad /usr/local/bin/
USER 10001:10001
EXPOSE 50051
# The socket answers once the server listens (Kubernetes uses the real
# grpc.health.v1 probe, see k8s/). Workers listen too: their health service
# is how orchestrators see them.
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
  CMD ["/bin/bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/50051"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/wavequad-server"]
CMD ["--listen", "0.0.0.0:50051", "--log-format", "json"]
