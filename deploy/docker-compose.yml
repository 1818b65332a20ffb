# Written by `swarm compose --robots 12 --speed 5 --env A` from the process recipe
# (deploy/supervise/src/recipe.rs); a test keeps it so. Without Docker, `swarm up` does the same.
# Mutual TLS over QUIC and access control per role: make the certificates first,
#   swarm certs --out deploy/certs --robots 12 --host router
# Each service mounts only its own identity's folder (deploy/certs/ca/ stays out), so
# each robot is its own service, robot-0..robot-11.
version: "3.8"

x-image: &image
  image: swarm:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile

services:
  router:
    <<: *image
    command: ["swarm", "router", "--listen=quic/0.0.0.0:7447", "--secure=/certs/router", "--robots=12"]
    ports:
      - "7447:7447/udp"
    volumes:
      - ./certs/router:/certs/router:ro

  world:
    <<: *image
    command: ["world-service", "--robots=12", "--speed=5.0", "--perception=images", "--connect=quic/router:7447", "--secure=/certs/world"]
    volumes:
      - ./certs/world:/certs/world:ro
    depends_on:
      - router

  # Identifies the robots' camera frames; scale it up to share the load.
  face:
    <<: *image
    command: ["face-service", "serve", "--connect=quic/router:7447", "--secure=/certs/face"]
    volumes:
      - ./certs/face:/certs/face:ro
    depends_on:
      - router

  robot-0:
    <<: *image
    command: ["robot-agent", "--id=0", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-0"]
    volumes:
      - ./certs/robot-0:/certs/robot-0:ro
      - robot-state:/state
    depends_on:
      - router

  robot-1:
    <<: *image
    command: ["robot-agent", "--id=1", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-1"]
    volumes:
      - ./certs/robot-1:/certs/robot-1:ro
      - robot-state:/state
    depends_on:
      - router

  robot-2:
    <<: *image
    command: ["robot-agent", "--id=2", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-2"]
    volumes:
      - ./certs/robot-2:/certs/robot-2:ro
      - robot-state:/state
    depends_on:
      - router

  robot-3:
    <<: *image
    command: ["robot-agent", "--id=3", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-3"]
    volumes:
      - ./certs/robot-3:/certs/robot-3:ro
      - robot-state:/state
    depends_on:
      - router

  robot-4:
    <<: *image
    command: ["robot-agent", "--id=4", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-4"]
    volumes:
      - ./certs/robot-4:/certs/robot-4:ro
      - robot-state:/state
    depends_on:
      - router

  robot-5:
    <<: *image
    command: ["robot-agent", "--id=5", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-5"]
    volumes:
      - ./certs/robot-5:/certs/robot-5:ro
      - robot-state:/state
    depends_on:
      - router

  robot-6:
    <<: *image
    command: ["robot-agent", "--id=6", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-6"]
    volumes:
      - ./certs/robot-6:/certs/robot-6:ro
      - robot-state:/state
    depends_on:
      - router

  robot-7:
    <<: *image
    command: ["robot-agent", "--id=7", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-7"]
    volumes:
      - ./certs/robot-7:/certs/robot-7:ro
      - robot-state:/state
    depends_on:
      - router

  robot-8:
    <<: *image
    command: ["robot-agent", "--id=8", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-8"]
    volumes:
      - ./certs/robot-8:/certs/robot-8:ro
      - robot-state:/state
    depends_on:
      - router

  robot-9:
    <<: *image
    command: ["robot-agent", "--id=9", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-9"]
    volumes:
      - ./certs/robot-9:/certs/robot-9:ro
      - robot-state:/state
    depends_on:
      - router

  robot-10:
    <<: *image
    command: ["robot-agent", "--id=10", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-10"]
    volumes:
      - ./certs/robot-10:/certs/robot-10:ro
      - robot-state:/state
    depends_on:
      - router

  robot-11:
    <<: *image
    command: ["robot-agent", "--id=11", "--future-tolerance-ms=2500", "--state-dir=/state", "--connect=quic/router:7447", "--secure=/certs/robot-11"]
    volumes:
      - ./certs/robot-11:/certs/robot-11:ro
      - robot-state:/state
    depends_on:
      - router

volumes:
  robot-state: {}
