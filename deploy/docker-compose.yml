# The swarm with Docker: one service per role, robots scaled with
#   docker compose -f deploy/docker-compose.yml up --scale robot=12
# Each robot takes its id from its container name (<project>-robot-N or <project>_robot_N,
# found through Docker's DNS). The world's --robots must match the scale. Without Docker,
# `swarm up` does the same.
version: "3.8"

x-image: &image
  image: swarm:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile

services:
  router:
    <<: *image
    command: ["swarm", "router", "--listen", "tcp/0.0.0.0:7447"]
    ports:
      - "7447:7447"

  world:
    <<: *image
    command: ["world-service", "--robots", "12", "--speed", "5", "--env", "A",
              "--perception", "images", "--connect", "tcp/router:7447"]
    environment:
      SWARM_RUN: default
    depends_on:
      - router

  # Identifies the robots' camera frames; scale it up to share the load.
  face:
    <<: *image
    command: ["face-service", "serve", "--connect", "tcp/router:7447"]
    environment:
      SWARM_RUN: default
    depends_on:
      - router

  robot:
    <<: *image
    command: ["robot-agent", "--env", "A", "--connect", "tcp/router:7447"]
    environment:
      SWARM_RUN: default
    depends_on:
      - router
