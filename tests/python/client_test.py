#!/usr/bin/python3
"""The Python client (client/python/orthonet on Debian's python3-grpcio) against a live orthonetd:
teach, recognize, correct by view_id, inspect and edit the memory, and the gRPC status codes.

usage: PYTHONPATH=build/client/python client_test.py HOST:PORT SHARED_DIR
"""
import math
import os
import struct
import sys
import types
import unittest

import grpc

import orthonet

TARGET = None
SHARED = None


def pcd(category, split, name):
    return orthonet.cloud_from_pcd_file(
        os.path.join(SHARED, "datasets/modelnet10", category, split, name))


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client = orthonet.Client(TARGET, timeout=30, client_name="python-test")

    @classmethod
    def tearDownClass(cls):
        cls.client.close()

    def test_1_teach_recognize_correct(self):
        c = self.client
        chairs = [pcd("chair", "train", f"chair_000{i}.pcd") for i in (1, 2, 3)]
        taught = c.teach("chair", chairs, request_id="py-teach-chair")
        self.assertTrue(taught.created)
        self.assertEqual(taught.stored_views, 3)
        # The retry id makes a repeated Teach a no-op with the same answer.
        again = c.teach("chair", chairs, request_id="py-teach-chair")
        self.assertEqual(list(again.view_ids), list(taught.view_ids))
        # A view of a named object (TeachRequest.object); a name past 128 characters is refused.
        named = c.teach("table", [pcd("table", "train", "table_0001.pcd")],
                        object_name="table_0001")
        self.assertEqual(named.stored_views, 1)
        table = c.get_category("table")
        self.assertEqual([v.object for v in table.views][-1], "table_0001")
        self.assertEqual(table.category.objects, 1)
        with self.assertRaises(grpc.RpcError) as refused:
            c.teach("table", [pcd("table", "train", "table_0001.pcd")], object_name="t" * 129)
        self.assertEqual(refused.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)

        # Read-your-writes: naming the version the Teach created (what a robot does when it asks
        # another daemon of the same memory); this daemon has it already.
        answer = c.recognize(chairs[0], min_memory_version=taught.memory_version)
        self.assertGreaterEqual(answer.memory_version, taught.memory_version)
        self.assertEqual(answer.category, "chair")
        self.assertTrue(answer.known)
        self.assertEqual(answer.distance, 0.0)
        self.assertEqual(len(answer.view_id), 32)
        q = answer.pose.orientation
        self.assertAlmostEqual(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, places=6)

        # A bed is not taught: whatever it is called, correct it by the returned view_id.
        bed = c.recognize(pcd("bed", "test", "bed_0516.pcd"))
        fixed = c.correct("bed", view_id=bed.view_id)
        self.assertTrue(fixed.created)
        self.assertEqual(c.recognize(pcd("bed", "test", "bed_0516.pcd")).category, "bed")

        # Plain xyz clouds work too (a box of random-ish points).
        box = [(x * 0.1, y * 0.05, ((x * 7 + y * 3) % 5) * 0.02) for x in range(10) for y in range(10)]
        self.assertTrue(c.teach("box", [orthonet.cloud_from_xyz(box, frame_id="camera")]).created)

        counts = {x.name: x.views for x in c.list_categories().categories}
        self.assertEqual(counts, {"bed": 1, "box": 1, "chair": 3, "table": 1})
        info = c.get_memory_info()
        self.assertEqual(info.views, 6)
        self.assertEqual(info.encoder, "good")

    def test_2_manage_memory(self):
        c = self.client
        shown = c.get_category("chair")
        self.assertEqual(len(shown.views), 3)
        self.assertEqual(shown.views[0].client, "python-test")
        drawn = c.get_view_images(shown.views[0].id)
        self.assertEqual([i.plane for i in drawn.images], ["front", "top", "right-side"])
        self.assertTrue(all(i.png.startswith(b"\x89PNG") for i in drawn.images))
        deleted = c.delete_view(shown.views[2].id)
        self.assertEqual(deleted.category_views, 2)
        merged = c.rename_category("box", "table")
        self.assertTrue(merged.merged)
        self.assertEqual(c.forget_category("bed").removed_views, 1)
        counts = {x.name: x.views for x in c.list_categories().categories}
        self.assertEqual(counts, {"chair": 2, "table": 2})

    def test_3_errors_are_grpc_statuses(self):
        c = self.client
        cases = [
            (lambda: c.recognize(orthonet.pb.PointCloud()), grpc.StatusCode.INVALID_ARGUMENT, "no points"),
            (lambda: c.teach("unknown", [pcd("chair", "train", "chair_0004.pcd")]),
             grpc.StatusCode.INVALID_ARGUMENT, "reserved"),
            (lambda: c.correct("chair", view_id="0" * 32), grpc.StatusCode.NOT_FOUND, "resend"),
            (lambda: c.forget_category("nothing"), grpc.StatusCode.NOT_FOUND, "nothing"),
            (lambda: c.delete_view(999999), grpc.StatusCode.NOT_FOUND, "GetCategory"),
            # The test's daemon has no frame_up: a cloud's up is refused, saying what to start.
            (lambda: c.recognize(orthonet.with_up(pcd("chair", "test", "chair_0890.pcd"), 0, 0, 1)),
             grpc.StatusCode.INVALID_ARGUMENT, "--frame-up"),
        ]
        for call, code, text in cases:
            with self.assertRaises(grpc.RpcError) as e:
                call()
            self.assertEqual(e.exception.code(), code)
            self.assertIn(text, e.exception.details())
        with self.assertRaises(ValueError):
            orthonet.cloud_from_xyz([1.0, 2.0])
        # Nothing was lost.
        counts = {x.name: x.views for x in c.list_categories().categories}
        self.assertEqual(counts, {"chair": 2, "table": 2})

    def test_4_depth_images_and_ros_point_clouds(self):
        c = self.client
        # A 40 x 40 depth crop (16UC1 millimetres) of a dome 10 cm high, 1 m from the camera; the
        # pixels outside it have no depth.
        fx = fy = 525.0
        cx = cy = 19.5
        mm = []
        for v in range(40):
            for u in range(40):
                r2 = ((u - 19.5) / 15) ** 2 + ((v - 19.5) / 15) ** 2
                mm.append(round(1000 - 100 * math.sqrt(1 - r2)) if r2 < 1 else 0)
        depth = struct.pack("<1600H", *mm)
        taught = c.teach("dome", [orthonet.cloud_from_depth_image(
            depth, fx, fy, cx, cy, width=40, height=40, encoding="16UC1")])
        self.assertEqual(taught.stored_views, 1)
        # The same points as a ROS node's organized PointCloud2 (NaN without depth).
        data = bytearray()
        nan = float("nan")
        for v in range(40):
            for u in range(40):
                z = mm[v * 40 + u] / 1000.0
                p = ((u - cx) * z / fx, (v - cy) * z / fy, z) if z else (nan, nan, nan)
                data += struct.pack("<3f", *p)
        field = types.SimpleNamespace
        msg = types.SimpleNamespace(
            header=types.SimpleNamespace(frame_id="camera_depth_optical_frame"), height=40,
            width=40, fields=[field(name=n, offset=4 * i, datatype=7, count=1)
                              for i, n in enumerate("xyz")],
            is_bigendian=False, point_step=12, row_step=480, data=bytes(data), is_dense=False)
        answer = c.recognize(orthonet.cloud_from_point_cloud2(msg))
        self.assertEqual(answer.category, "dome")
        self.assertLess(answer.distance, 1e-4)
        self.assertEqual(answer.pose.frame_id, "camera_depth_optical_frame")
        with self.assertRaises(grpc.RpcError) as e:
            c.recognize(orthonet.cloud_from_depth_image(depth[:-2], fx, fy, cx, cy, width=40,
                                                        height=40, encoding="16UC1"))
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("depth image data has 3198 bytes", e.exception.details())
        with self.assertRaises(ValueError):
            orthonet.cloud_from_depth_image(depth, fx, fy, cx, cy)  # raw bytes without a size

    def test_5_scenes(self):
        c = self.client
        scene = orthonet.cloud_from_pcd_file(os.path.join(SHARED, "datasets/mosd/learn/learn0.pcd"))
        found = c.recognize_scene(scene, max_objects=5, return_indices=True)
        self.assertEqual(len(found.objects), 2)  # the two boxes of that frame
        self.assertTrue(found.organized)
        self.assertEqual(len(found.objects[0].indices), found.objects[0].points)
        taught = c.teach("scene-box", view_ids=[found.objects[0].recognition.view_id])
        self.assertEqual(taught.stored_views, 1)
        again = c.recognize_scene(scene)
        self.assertEqual(again.objects[0].recognition.category, "scene-box")
        self.assertEqual(len(again.objects[0].indices), 0)  # not asked for
        c.forget_category("scene-box")
        with self.assertRaises(grpc.RpcError) as e:
            c.recognize_scene(orthonet.cloud_from_xyz([(0, 0, 1), (0, 1, 1), (1, 0, 1)]))
        self.assertEqual(e.exception.code(), grpc.StatusCode.FAILED_PRECONDITION)
        self.assertIn("no support plane", e.exception.details())

    def test_5b_tracks(self):
        c = self.client
        pcd = lambda name: orthonet.cloud_from_pcd_file(
            os.path.join(SHARED, "datasets/modelnet10/bed/test", name))
        for i, name in enumerate(["bed_0516.pcd", "bed_0517.pcd", "bed_0518.pcd"]):
            r = c.recognize(pcd(name), track_id="py-bed")
            self.assertEqual(r.track.track_id, "py-bed")
            self.assertEqual(r.track.views, i + 1)
        taught = c.teach("py-bunk", track_id="py-bed")
        self.assertGreaterEqual(taught.stored_views, 1)
        corrected = c.correct("py-cot", track_id="py-bed")
        self.assertGreaterEqual(corrected.stored_views, 1)
        scene = orthonet.cloud_from_pcd_file(os.path.join(SHARED, "datasets/mosd/learn/learn0.pcd"))
        ids = None
        for _ in range(2):
            found = c.recognize_scene(scene, stream_id="py-cam",
                                      world_from_camera=(0, 0, 0, 0, 0, 0, 1))
            now = sorted(o.track_id for o in found.objects)
            self.assertTrue(all(i.startswith("py-cam/") for i in now))
            self.assertEqual(ids or now, now)
            ids = now
        with self.assertRaises(grpc.RpcError) as e:
            c.teach("py-bunk", track_id="never-seen")
        self.assertEqual(e.exception.code(), grpc.StatusCode.NOT_FOUND)
        with self.assertRaises(grpc.RpcError) as e:
            c.recognize_scene(scene, stream_id="py-cam", world_from_camera=(0, 0, 0, 0, 0, 0, 0))
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        c.forget_category("py-bunk")
        c.forget_category("py-cot")

    def test_6_classifier_head(self):
        c = self.client
        categories = sorted(x.name for x in c.list_categories().categories)
        trained = c.train_classifier(wait=True, epochs=20, hidden_layers=[16], seed=2)
        self.assertTrue(trained.info.ready, trained.info.problem)
        self.assertEqual(list(c.get_classifier_info().categories), categories)
        answer = c.recognize(pcd("chair", "train", "chair_0001.pcd"))
        self.assertEqual(answer.decided_by, orthonet.pb.DECIDER_HEAD)
        self.assertEqual(answer.category, "chair")
        with self.assertRaises(grpc.RpcError) as e:
            c.train_classifier(linear=True, hidden_layers=[8])
        self.assertEqual(e.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    TARGET, SHARED = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v"])
