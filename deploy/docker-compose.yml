# Written by `swarm compose --robots 12 --speed 5 --env A` from the process recipe
# (deploy/src/procs/recipe.rs); a test keeps it so. Robots are scaled with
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
    command: ["swarm", "router", "--listen", "tcp/0.0.0.0:7447", "--insecure"]
    ports:
      - "7447:7447"

  world:
    <<: *image
    command: ["world-service", "--run", "default", "--connect", "tcp/router:7447", "--env", "A", "--perception", "images", "--robots", "12", "--speed", "5", "--seed", "1", "--duration", "0"]
    depends_on:
      - router

  # Identifies the robots' camera frames; scale it up to share the load.
  face:
    <<: *image
    command: ["face-service", "serve", "--run", "default", "--connect", "tcp/router:7447", "--env", "A"]
    depends_on:
      - router

  robot:
    <<: *image
    command: ["robot-agent", "--run", "default", "--connect", "tcp/router:7447", "--env", "A", "--future-tolerance-ms", "2500"]
    depends_on:
      - router
