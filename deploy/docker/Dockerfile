# oldex-server (and the tools) built from Debian 12 packages only.
#   docker build -f deploy/docker/Dockerfile -t oldex .
#   docker run -p 50051:50051 -v oldex-data:/var/lib/oldex oldex
#   docker run --entrypoint oldex-web oldex --listen 0.0.0.0:8080 --allow-insecure-listen --server HOST:50051
FROM debian:12 AS build
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
 && cmake --build build -j"$(nproc)" --target oldex-server oldex-robotd oldexctl oldex-web
# The Debian packages that own the shared libraries the binaries load: the runtime image
# installs exactly those (no -dev packages).
RUN for b in build/server/oldex-server build/robotd/oldex-robotd build/clients/oldexctl/oldexctl \
      build/clients/web/oldex-web; do \
      ldd "$b" | awk '/=> \// {print $3}'; done | sort -u | while read -r lib; do \
      p=$(realpath "$lib"); dpkg -S "$p" 2>/dev/null || dpkg -S "${p#/usr}" 2>/dev/null || true; \
    done | cut -d: -f1 | sort -u > /runtime-packages

FROM debian:12-slim
COPY --from=build /runtime-packages /tmp/runtime-packages
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      $(cat /tmp/runtime-packages) ca-certificates graphviz \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages \
 && useradd --system --home-dir /var/lib/oldex --shell /usr/sbin/nologin oldex \
 && mkdir -p /var/lib/oldex /etc/oldex && chown oldex:oldex /var/lib/oldex
COPY --from=build /src/build/server/oldex-server /src/build/robotd/oldex-robotd \
     /src/build/clients/oldexctl/oldexctl /src/build/clients/web/oldex-web /usr/local/bin/
COPY deploy/server/oldex-server.txtpb /etc/oldex/server.txtpb
USER oldex
VOLUME /var/lib/oldex
EXPOSE 50051 9464
# Serve on every interface inside the container; metrics on 9464.  Plaintext (--allow-insecure)
# for a container network behind a TLS proxy; for TLS mount certificates and pass --tls-cert and
# --tls-key instead (docs/security.md).
ENTRYPOINT ["/usr/local/bin/oldex-server", "--config", "/etc/oldex/server.txtpb", \
            "--listen", "0.0.0.0:50051", "--allow-insecure", "--metrics-listen", "0.0.0.0:9464", \
            "--data-dir", "/var/lib/oldex"]
