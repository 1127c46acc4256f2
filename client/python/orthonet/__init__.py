"""orthonet: Python client for the orthonetd object recognition daemon.

A thin layer over the generated gRPC stubs (orthonet.v1), for Debian's python3-grpcio:

    from orthonet import Client, cloud_from_pcd_file
    client = Client("127.0.0.1:50051", client_name="my-robot")
    answer = client.recognize(cloud_from_pcd_file("mug.pcd"))
    if answer.category != "mug":
        client.correct("mug", view_id=answer.view_id)

Errors are grpc.RpcError with .code() and .details() (see the proto for each RPC's codes).
"""
from orthonet.client import (  # noqa: F401
    Client, cloud_from_depth_image, cloud_from_pcd_file, cloud_from_point_cloud2, cloud_from_xyz,
    with_up)
from orthonet.v1 import orthonet_pb2 as pb  # noqa: F401
