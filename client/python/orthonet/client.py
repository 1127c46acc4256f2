"""orthonet.Client: one method per RPC of orthonet.v1.Recognizer, each with a deadline."""
import grpc

from orthonet.v1 import orthonet_pb2 as pb
from orthonet.v1 import orthonet_pb2_grpc as pb_grpc


def cloud_from_xyz(points, frame_id=""):
    """A PointCloud from x, y, z triples: a flat sequence or rows of 3 (lists, tuples, numpy)."""
    flat = []
    for p in points:
        if hasattr(p, "__len__"):
            if len(p) != 3:
                raise ValueError("each point needs exactly 3 coordinates")
            flat.extend(float(v) for v in p)
        else:
            flat.append(float(p))
    if len(flat) % 3:
        raise ValueError("the number of coordinates must be a multiple of 3")
    return pb.PointCloud(xyz=flat, frame_id=frame_id)


def with_up(cloud, x, y, z):
    """Sets the cloud's up (PointCloud.up: the direction that is up in its coordinates, from the
    robot's TF; for a daemon with frame_up set) and returns the cloud."""
    cloud.up.x, cloud.up.y, cloud.up.z = float(x), float(y), float(z)
    return cloud


def cloud_from_pcd_file(path, frame_id=""):
    """A PointCloud carrying a PCD file's bytes (the daemon decodes it)."""
    with open(path, "rb") as f:
        return pb.PointCloud(pcd=f.read(), frame_id=frame_id)


def cloud_from_depth_image(depth, fx, fy, cx, cy, width=None, height=None, encoding=None,
                           mask=None, rgb=None, crop_x=0, crop_y=0, min_depth=0.0, max_depth=0.0,
                           frame_id=""):
    """A PointCloud carrying a depth image (the daemon back-projects it, dropping pixels without
    depth). depth: a 2-D numpy array of uint16 millimetres or float32 metres, or the raw bytes
    with width, height and encoding ("16UC1" or "32FC1"). fx, fy, cx, cy: the camera's
    intrinsics in pixels (CameraInfo K[0], K[4], K[2], K[5]); crop_x, crop_y: where the image's
    top-left pixel lies in the full image when it is a crop. mask: optional, one byte (or bool)
    per pixel, non-zero = the object's pixels; rgb: optional, 3 bytes per pixel."""
    if hasattr(depth, "dtype") and hasattr(depth, "shape"):
        if len(depth.shape) != 2:
            raise ValueError("depth must be a 2-D array (height x width)")
        height, width = int(depth.shape[0]), int(depth.shape[1])
        kind = str(depth.dtype)
        if kind == "uint16":
            encoding = "16UC1"
        elif kind == "float32":
            encoding = "32FC1"
        else:
            raise ValueError("depth must be uint16 (millimetres) or float32 (metres), not " + kind)
        data = depth.astype(depth.dtype.newbyteorder("<"), copy=False).tobytes()
    else:
        if width is None or height is None or encoding is None:
            raise ValueError("raw depth bytes need width, height and encoding")
        data = bytes(depth)
    image = pb.DepthImage(width=width, height=height, encoding=encoding, data=data, fx=fx, fy=fy,
                          cx=cx, cy=cy, crop_x=crop_x, crop_y=crop_y, min_depth=min_depth,
                          max_depth=max_depth)
    if mask is not None:
        image.mask = mask.astype("uint8").tobytes() if hasattr(mask, "astype") else bytes(mask)
    if rgb is not None:
        image.rgb = rgb.astype("uint8").tobytes() if hasattr(rgb, "astype") else bytes(rgb)
    return pb.PointCloud(depth=image, frame_id=frame_id)


def cloud_from_point_cloud2(msg, frame_id=None):
    """A PointCloud carrying a ROS sensor_msgs/PointCloud2 as it is (rospy or rclpy: any object
    with its fields), for a node that forwards what its camera publishes. frame_id defaults to
    the message header's."""
    pc2 = pb.PointCloud2(height=msg.height, width=msg.width, is_bigendian=bool(msg.is_bigendian),
                         point_step=msg.point_step, row_step=msg.row_step, data=bytes(msg.data),
                         is_dense=bool(msg.is_dense))
    for f in msg.fields:
        pc2.fields.add(name=f.name, offset=f.offset, datatype=f.datatype, count=f.count)
    if frame_id is None:
        header = getattr(msg, "header", None)
        frame_id = getattr(header, "frame_id", "") if header is not None else ""
    return pb.PointCloud(point_cloud2=pc2, frame_id=frame_id)


class Client:
    """Synchronous client. target: "host:port" or "unix:/path" (plaintext), or pass a channel."""

    def __init__(self, target=None, timeout=10.0, client_name="", channel=None,
                 max_message_bytes=64 << 20, token="", tls_root_ca=None):
        if channel is None:
            if target is None:
                raise ValueError("give a target or a channel")
            options = [("grpc.max_send_message_length", max_message_bytes),
                       ("grpc.max_receive_message_length", max_message_bytes)]
            if tls_root_ca is not None:  # PEM bytes of the CA that signed the daemon's certificate
                channel = grpc.secure_channel(
                    target, grpc.ssl_channel_credentials(root_certificates=tls_root_ca), options)
            else:
                channel = grpc.insecure_channel(target, options=options)
        self._channel = channel
        self._stub = pb_grpc.RecognizerStub(channel)
        self.timeout = timeout
        # Sent as "orthonet-client" metadata; stored with every view this client teaches.
        self._metadata = [("orthonet-client", client_name)] if client_name else []
        if token:  # for a daemon with tokens_file
            self._metadata.append(("authorization", "Bearer " + token))

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, method, request):
        return method(request, timeout=self.timeout, metadata=self._metadata)

    def recognize(self, cloud, top_k=0, min_memory_version=0, track_id=""):
        """min_memory_version: the memory_version a write returned (perhaps through another
        daemon of the same memory); the answer waits until this daemon serves it.
        track_id: the object this view is of, as the caller tracks it; the response's `track`
        answers from all of that track's views so far."""
        return self._call(self._stub.Recognize,
                          pb.RecognizeRequest(cloud=cloud, top_k=top_k,
                                              min_memory_version=min_memory_version,
                                              track_id=track_id))

    def recognize_scene(self, scene, stream_id="", world_from_camera=None, **options):
        """Every object on the table in a whole frame, each recognized. options: the fields of
        SceneOptions (max_objects, min_object_size, return_indices, top_k, ...).
        stream_id: follow the objects of this camera stream from frame to frame (each object's
        track_id and track answer); world_from_camera: the camera's pose then, a pb.Transform
        or (tx, ty, tz, qx, qy, qz, qw)."""
        request = pb.RecognizeSceneRequest(cloud=scene, options=pb.SceneOptions(**options),
                                           stream_id=stream_id)
        if world_from_camera is not None:
            if not isinstance(world_from_camera, pb.Transform):
                tx, ty, tz, qx, qy, qz, qw = world_from_camera
                world_from_camera = pb.Transform(
                    translation=pb.Vector3(x=tx, y=ty, z=tz),
                    rotation=pb.Quaternion(x=qx, y=qy, z=qz, w=qw))
            request.world_from_camera.CopyFrom(world_from_camera)
        return self._call(self._stub.RecognizeScene, request)

    def teach(self, category, views=(), request_id="", camera_views=0, view_ids=(),
              track_id="", object_name=""):
        """camera_views: also store each (complete) view as that many camera views of it.
        view_ids: views of recent recognize / recognize_scene answers, taught without resending.
        track_id: a track of recognize calls; its key views are taught.
        object_name: the name of the one object these views show (the same in every call that
        teaches it), so that the calibrated unknown counts it once."""
        return self._call(self._stub.Teach,
                          pb.TeachRequest(category=category, views=list(views),
                                          request_id=request_id, camera_views=camera_views,
                                          view_ids=list(view_ids), track_id=track_id,
                                          object=object_name))

    def correct(self, category, view_id="", cloud=None, request_id="", track_id=""):
        """Stores the view of a recent recognize (view_id), a cloud, or a track's key views
        (track_id) under the right category."""
        if not view_id and cloud is None and not track_id:
            raise ValueError("give the view_id of a recent recognize, the cloud or a track_id")
        request = pb.CorrectRequest(category=category, view_id=view_id, request_id=request_id,
                                    track_id=track_id)
        if cloud is not None:
            request.cloud.CopyFrom(cloud)
        return self._call(self._stub.Correct, request)

    def list_categories(self):
        return self._call(self._stub.ListCategories, pb.ListCategoriesRequest())

    def get_memory_info(self):
        return self._call(self._stub.GetMemoryInfo, pb.GetMemoryInfoRequest())

    def get_category(self, category):
        return self._call(self._stub.GetCategory, pb.GetCategoryRequest(category=category))

    def get_stream_frame(self, stream_id, after_frame=0):
        """A camera stream's last frame (response.cloud) and its answer (response.scene)."""
        return self._call(self._stub.GetStreamFrame,
                          pb.GetStreamFrameRequest(stream_id=stream_id, after_frame=after_frame))

    def get_view_images(self, view_id):
        """A stored view's three projections as PNG bytes (response.images[i].png)."""
        return self._call(self._stub.GetViewImages, pb.GetViewImagesRequest(view_id=view_id))

    def forget_category(self, category):
        return self._call(self._stub.ForgetCategory, pb.ForgetCategoryRequest(category=category))

    def delete_view(self, view_id):
        return self._call(self._stub.DeleteView, pb.DeleteViewRequest(view_id=view_id))

    def rename_category(self, category, new_name):
        return self._call(self._stub.RenameCategory,
                          pb.RenameCategoryRequest(category=category, new_name=new_name))

    def backup(self, file_name=""):
        """A consistent copy of the memory in the daemon's backup folder (empty: a dated name)."""
        return self._call(self._stub.Backup, pb.BackupRequest(file_name=file_name))

    def get_stats(self):
        return self._call(self._stub.GetStats, pb.GetStatsRequest())

    def train_classifier(self, wait=False, timeout=None, **settings):
        """Trains the classifier head (settings: the fields of TrainClassifierRequest, e.g.
        epochs=50, hidden_layers=[256], linear=True, seed=3, frames="all"). wait=True returns
        when the training is done, within `timeout` seconds (default: this client's timeout)."""
        request = pb.TrainClassifierRequest(wait=wait, **settings)
        return self._stub.TrainClassifier(request, timeout=timeout or self.timeout,
                                          metadata=self._metadata)

    def get_classifier_info(self):
        return self._call(self._stub.GetClassifierInfo, pb.GetClassifierInfoRequest())
