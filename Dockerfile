# Multi-stage build of the pickcell binary. The default cell and its data are embedded in the
# binary, so the runtime image needs nothing else.
#
# Note: no Docker engine runs on the machines this project is developed and tested on, so this
# file has never been built there; it is kept in step with Cargo.toml by hand.

FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY benches ./benches
COPY examples ./examples
COPY config ./config
COPY data ./data
RUN cargo build --release --locked --bin pickcell

FROM debian:bookworm-slim
RUN useradd --system --no-create-home pickcell
COPY --from=build /src/target/release/pickcell /usr/local/bin/pickcell
USER pickcell
ENTRYPOINT ["/usr/local/bin/pickcell"]
CMD ["check-config"]
