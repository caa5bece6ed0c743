#!/usr/bin/env python3
"""Submit a scene to sonodem-server from Python, watch it, print R_max.

The example for programs (notebooks, optimisers, sweeps) that call the
service directly. It uses Debian's python3-grpcio and python3-protobuf with
stubs generated at build time into build/python:

    python3 tests/python/submit_single_bubble.py --server 127.0.0.1:50051 \
        --stubs build/python --scene single-bubble.json

Against a server with --auth-tokens, give --token (or SONODEM_TOKEN); with
TLS, --tls-ca (the CA of the server's certificate).

Prints one line `R_max_m <value>` (the largest stored radius) and exits 0
when the job succeeded.
"""
import argparse
import os
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--stubs", required=True, help="directory holding sonodem/v1/*_pb2*.py")
    parser.add_argument("--scene", required=True, help="scene file (JSON)")
    parser.add_argument("--token", default=os.environ.get("SONODEM_TOKEN", ""),
                        help="bearer token (env SONODEM_TOKEN)")
    parser.add_argument("--tls-ca", default="", help="PEM file of the CA of the server's certificate")
    args = parser.parse_args()
    # Per call, not as channel credentials: gRPC sends call credentials only
    # over TLS, and a loopback server may check tokens without it.
    auth = [("authorization", f"Bearer {args.token}")] if args.token else None

    sys.path.insert(0, args.stubs)
    import grpc
    from google.protobuf import json_format
    from sonodem.v1 import job_service_pb2 as api
    from sonodem.v1 import job_service_pb2_grpc as api_grpc
    from sonodem.v1 import scene_pb2

    with open(args.scene) as f:
        scene = json_format.Parse(f.read(), scene_pb2.Scene())

    if args.tls_ca:
        with open(args.tls_ca, "rb") as f:
            channel = grpc.secure_channel(args.server, grpc.ssl_channel_credentials(root_certificates=f.read()))
    else:
        channel = grpc.insecure_channel(args.server)
    with channel:
        stub = api_grpc.SimulationServiceStub(channel)
        job = stub.SubmitJob(api.SubmitJobRequest(scene=scene), timeout=30, metadata=auth).job
        print(f"submitted {job.id}", file=sys.stderr)

        final = None
        for event in stub.WatchJob(api.WatchJobRequest(job_id=job.id), timeout=600, metadata=auth):
            final = event.job
            print(f"  {api.JobState.Name(final.state):<10} {100 * final.progress.fraction:5.1f}%",
                  file=sys.stderr)
        if final is None or final.state != api.SUCCEEDED:
            state = api.JobState.Name(final.state) if final else "no events"
            print(f"job {job.id} ended {state}: {final.error.message if final else ''}", file=sys.stderr)
            return 1

        radius = stub.ReadSeries(api.ReadSeriesRequest(job_id=job.id, name="bubble/radius"), timeout=60,
                                 metadata=auth)
        r_max = max(radius.value)
        print(f"R_max_m {r_max:.9e}")
        # The stored samples agree with the solver's own extreme.
        summary = stub.GetJob(api.GetJobRequest(job_id=job.id), timeout=30, metadata=auth).summary
        print(f"summary bubble.radius_max_m {summary['bubble.radius_max_m']:.9e}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
