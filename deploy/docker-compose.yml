# Written by `swarm compose --robots 12 --speed 5 --env A` from the process recipe
# (deploy/supervise/src/recipe.rs); a test keeps it so. Robots are scaled with
#   docker compose -f deploy/docker-compose.yml up --scale robot=12
# Each robot takes its id from its container name (<project>-robot-N or <project>_robot_N,
# found through Docker's DNS). The world's --robots must match the scale. Without Docker,
# `swarm up` does the same.
# Mutual TLS over QUIC and access control per role: make the certificates first,
#   swarm certs --out deploy/certs --robots 13 --host router
version: "3.8"

x-image: &image
  image: swarm:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile

services:
  router:
    <<: *image
    command: ["swarm", "router", "--listen=quic/0.0.0.0:7447", "--secure=/certs", "--robots=13"]
    ports:
      - "7447:7447/udp"
    volumes:
      - ./certs:/certs:ro

  world:
    <<: *image
    command: ["world-service", "--robots=12", "--speed=5.0", "--perception=images", "--connect=quic/router:7447", "--secure=/certs"]
    volumes:
      - ./certs:/certs:ro
    depends_on:
      - router

  # Identifies the robots' camera frames; scale it up to share the load.
  face:
    <<: *image
    command: ["face-service", "serve", "--connect=quic/router:7447", "--secure=/certs"]
    volumes:
      - ./certs:/certs:ro
    depends_on:
      - router

  robot:
    <<: *image
    command: ["robot-agent", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs"]
    volumes:
      - ./certs:/certs:ro
      - robot-state:/state
    depends_on:
      - router

volumes:
  robot-state: {}
