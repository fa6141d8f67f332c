# docker/Dockerfile: the pocketd image (the server and the `pocket` client).
#
# Build from the repository root (the context; .dockerignore keeps build trees
# out of it):
#   docker build -f docker/Dockerfile -t pocketing/pocketd .
#   podman build --format docker -f docker/Dockerfile -t pocketing/pocketd .
# (--format docker keeps the HEALTHCHECK, which the OCI image format lacks.)
# Run: docker run -p 50051:50051 pocketing/pocketd --workers=2
# (plaintext; docker/compose.yaml and docker/k8s run it with TLS, tokens and
# metrics: docs/deployment.md).
# (arguments are appended to the ENTRYPOINT's flags; a repeated flag wins).
#
# Build arguments:
#   BASE  the base of both stages, a Debian bookworm root. Default
#         debian:bookworm-slim; docker/test-image.sh passes a local base made
#         by debootstrap --variant=minbase.
#   JOBS  parallel compile jobs in the build stage. Default 2.
# A build may mount a ccache directory at /ccache (podman build -v DIR:/ccache,
# as docker/test-image.sh does); without it /ccache starts empty and the build
# compiles everything.

ARG BASE=debian:bookworm-slim

# ---- build: the toolchain and -dev packages, a Release build of the two
# binaries, and the list of Debian packages that own their shared libraries.
FROM ${BASE} AS build
ARG JOBS=2
ENV DEBIAN_FRONTEND=noninteractive
# The packages come through the same script as everywhere else; --build-only
# leaves out what only tests, benchmarks and checks use. Copied alone first so
# that this layer stays cached while sources change.
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN /src/scripts/install-deps.sh --build-only && rm -rf /var/lib/apt/lists/*
COPY . /src
ENV CCACHE_DIR=/ccache CCACHE_BASEDIR=/src CCACHE_MAXSIZE=2G
RUN mkdir -p /ccache \
 && launcher=$(command -v ccache || true) \
 && cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DPOCKETING_BUILD_TESTS=OFF -DPOCKETING_BUILD_BENCH=OFF \
      ${launcher:+-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher} \
 && ninja -C /build -j "${JOBS}" pocketd pocket \
 && mkdir -p /out/bin \
 && install -m 0755 -s /build/server/pocketd /build/client/pocket /out/bin/ \
 && /src/docker/runtime-packages.sh /out/bin/pocketd /out/bin/pocket > /out/runtime-packages.txt \
 && cat /out/runtime-packages.txt \
 && rm -rf /build

# ---- certs: openssl and docker/make-dev-certs.sh, for docker/compose.yaml's
# one-shot `certs` service, which makes development certificates and tokens
# into a volume when the stack starts (none is committed). Not part of the
# pocketd image (the runtime stage below is the last, the default target).
FROM ${BASE} AS certs
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends openssl \
 && apt-get clean && rm -rf /var/lib/apt/lists/*
COPY docker/make-dev-certs.sh /usr/local/bin/make-dev-certs.sh
ENTRYPOINT ["/bin/sh", "/usr/local/bin/make-dev-certs.sh"]

# ---- runtime: the base, the runtime libraries (exactly the packages listed
# above, at the versions the binaries were linked against), the two binaries
# and a non-root user. No compiler, no -dev packages, no apt lists.
FROM ${BASE} AS runtime
ARG POCKETING_VERSION=0.1.0
LABEL org.opencontainers.image.title="pocketd" \
      org.opencontainers.image.description="pocketing.v1 gRPC service: contour-parallel pocket toolpaths by fast marching" \
      org.opencontainers.image.licenses="Apache-2.0" \
      org.opencontainers.image.version="${POCKETING_VERSION}"
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
# Docs, man pages and translations are not installed (as in the slim images;
# copyright files are kept).
RUN printf '%s\n' 'path-exclude /usr/share/doc/*' 'path-include /usr/share/doc/*/copyright' \
      'path-exclude /usr/share/man/*' 'path-exclude /usr/share/info/*' \
      'path-exclude /usr/share/locale/*' 'path-include /usr/share/locale/locale.alias' \
      > /etc/dpkg/dpkg.cfg.d/pocketing-excludes \
 && apt-get update -q \
 && xargs -a /tmp/runtime-packages.txt apt-get install -y -q --no-install-recommends \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log \
      /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --user-group --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin pocketd
COPY --from=build /out/bin/pocketd /out/bin/pocket /usr/local/bin/
COPY LICENSE /usr/share/doc/pocketing/LICENSE
# Numeric, so that Kubernetes' runAsNonRoot can verify it.
USER 10001:10001
# 50051: gRPC (TLS with --tls-cert/--tls-key); 9090: Prometheus metrics
# when run with --metrics-listen=0.0.0.0:9090 (compose and k8s do).
EXPOSE 50051 9090
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["pocket", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
ENTRYPOINT ["pocketd", "--listen", "0.0.0.0:50051"]
