# kiln in a container: builds on Debian 12 from packages.txt, runs the tests
# during the build, and ends in an image whose entrypoint is `kiln`:
#   docker build -t kiln .
#   docker run --rm -v "$PWD:/w" kiln bake /w/assets/demo/demo.kiln.json --root /w/assets -o /w/out
FROM debian:12
COPY . /src/kiln
WORKDIR /src/kiln
RUN ./build.sh test && ./build.sh build && cp build/kiln /usr/local/bin/kiln \
    && rm -rf build build-check tests/tools/node_modules
WORKDIR /w
ENTRYPOINT ["/usr/local/bin/kiln"]
