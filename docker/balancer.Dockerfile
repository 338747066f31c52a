# nginx from Debian bookworm as a gRPC load balancer for the compose "replicas" profile.
FROM debian:bookworm-slim
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends nginx-light && \
    rm -rf /var/lib/apt/lists/*
COPY nginx-grpc.conf /etc/nginx/nginx.conf
EXPOSE 50061
CMD ["nginx", "-g", "daemon off;"]
