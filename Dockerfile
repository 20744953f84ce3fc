# kiln in a container: builds on Debian 12 from packages.txt and
# packages-test.txt, runs the tests
# during the build, and ends in an image whose entrypoint is `kiln`:
#   docker build -t kiln .
#   docker run --rm -v "$PWD:/w" kiln bake /w/assets/demo/demo.kiln.json --root /w/assets -o /w/out
# or as a bake service (docs/serve.md; `docker stop` sends the SIGTERM it
# shuts down on):
#   docker run -p 8765:8765 -v kiln-data:/data -v "$PWD/token:/token:ro" kiln \
#     serve --listen 0.0.0.0:8765 --token-file /token --data /data
FROM debian:12
COPY . /src/kiln
WORKDIR /src/kiln
# cmake --install puts kiln in /usr/local/bin and the OpenImageIO module it
# loads on first use in /usr/local/lib/kiln (docs/performance.md).
RUN ./build.sh test && ./build.sh build && cmake --install build --prefix /usr/local \
    && rm -rf build build-check tests/tools/node_modules
WORKDIR /w
EXPOSE 8765
ENTRYPOINT ["/usr/local/bin/kiln"]
