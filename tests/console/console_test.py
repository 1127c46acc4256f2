#!/usr/bin/python3
"""The teaching console end to end in a real browser: Debian's headless Chromium, driven through
chromedriver by Selenium, loads orthonet-console's page against a real orthonetd (the default
CNN encoder, a tokens file), uploads a real mOSD frame, clicks an object, teaches it, renames its
category and deletes a view, and each edit is checked through gRPC (the Python client). Bad input
through the page (a wrong token, a file that is not a PCD, a 2 GiB upload, an empty name, a
daemon that is down) must show a clear message and change nothing in the memory.

usage: PYTHONPATH=build/client/python console_test.py ORTHONETD ORTHONET_CONSOLE SHARED_DIR
With ORTHONET_CONSOLE_SCREENSHOTS=DIR it saves a screenshot of each page there (docs/images/).
"""
import http.client
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import zlib

import orthonet
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.common.exceptions import TimeoutException
from selenium.webdriver.common.by import By
from selenium.webdriver.support import expected_conditions
from selenium.webdriver.support.ui import WebDriverWait

ORTHONETD = CONSOLE = SHARED = None
MANAGE_TOKEN = "teacher-secret-0123456789abcdef"
FRAME = "datasets/mosd/learn/learn0.pcd"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_line(log_path, text, process, seconds=120):
    deadline = time.time() + seconds
    while time.time() < deadline:
        with open(log_path, errors="replace") as f:
            if text in f.read():
                return
        if process.poll() is not None:
            break
        time.sleep(0.1)
    with open(log_path, errors="replace") as f:
        raise RuntimeError(f"{text!r} never appeared:\n{f.read()}")


def read_reply(sock):
    """One HTTP reply, read whole: its headers and its body may come in separate segments."""
    data = b""
    while b"\r\n\r\n" not in data and (chunk := sock.recv(65536)):
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    length = 0
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            length = int(line.split(b":", 1)[1])
    while len(body) < length and (chunk := sock.recv(65536)):
        body += chunk
    return (head + b"\r\n\r\n" + body).decode(errors="replace")


def table_depth(width=320, height=240):
    """Millimetres, row by row: a table 1 m below a camera looking straight down, with a 12 cm
    box on it (fx = fy = 260, centred)."""
    rows = []
    for v in range(height):
        row = []
        for u in range(width):
            x, y = (u - width / 2) / 260.0, (v - height / 2) / 260.0
            depth = 1000
            if abs(x) > 0.45 or abs(y) > 0.35:
                depth = 0  # beyond the table: no depth
            elif abs(x - 0.05) < 0.06 and abs(y) < 0.06:
                depth = 880  # the box's top, 12 cm above the table
            row.append(depth)
        rows.append(row)
    return rows


def depth_png(path, width=320, height=240):
    """table_depth as a 16-bit PNG, written by hand with zlib (no imaging library)."""
    rows = [b"\x00" + struct.pack(f">{width}H", *row) for row in table_depth(width, height)]
    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(b"".join(rows))) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


class ConsoleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="orthonet_console_test_")
        with open(os.path.join(cls.dir, "tokens"), "w") as f:
            f.write(f"manage {MANAGE_TOKEN}\n")
        cls.daemon_port = free_port()
        cls.target = f"127.0.0.1:{cls.daemon_port}"
        cls.start_daemon()
        port = free_port()
        cls.url = f"http://127.0.0.1:{port}"
        cls.console_log = os.path.join(cls.dir, "console.log")
        with open(cls.console_log, "w") as log:
            cls.console = subprocess.Popen(
                [CONSOLE, "--listen", f"127.0.0.1:{port}", "--target", cls.target],
                stdout=log, stderr=subprocess.STDOUT)
        wait_for_line(cls.console_log, "serving", cls.console)
        cls.grpc = orthonet.Client(cls.target, timeout=60, token=MANAGE_TOKEN)
        options = webdriver.ChromeOptions()
        options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     "--window-size=1400,1000", "--no-first-run", "--disable-extensions"):
            options.add_argument(flag)
        cls.browser = webdriver.Chrome(
            service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
            options=options)
        cls.browser.get(cls.url + "/")
        cls.screenshots = os.environ.get("ORTHONET_CONSOLE_SCREENSHOTS")

    @classmethod
    def start_daemon(cls):
        cls.daemon_log = os.path.join(cls.dir, "orthonetd.log")
        with open(cls.daemon_log, "a") as log:
            cls.daemon = subprocess.Popen(
                [ORTHONETD, "--listen", cls.target, "--database",
                 os.path.join(cls.dir, "memory.db"), "--tokens-file",
                 os.path.join(cls.dir, "tokens"), "--cnn-model",
                 os.path.join(SHARED, "models/mobilenetv2-12-int8-dequant-f32.onnx")],
                stdout=log, stderr=subprocess.STDOUT)
        wait_for_line(cls.daemon_log, "serving", cls.daemon)

    @classmethod
    def tearDownClass(cls):
        cls.browser.quit()
        cls.grpc.close()
        for p in (cls.console, cls.daemon):
            if p.poll() is None:
                p.terminate()
                p.wait(30)
        shutil.rmtree(cls.dir, ignore_errors=True)

    # --- helpers -----------------------------------------------------------------------------

    def el(self, element_id):
        return self.browser.find_element(By.ID, element_id)

    def wait(self, condition, seconds=90):
        try:
            return WebDriverWait(self.browser, seconds).until(lambda b: condition())
        except TimeoutException:
            # What the page showed, and the two processes' logs' ends: why it never came.
            page = self.browser.execute_script(
                "return ['message', 'scene-summary', 'follow-state', 'daemon-state']"
                ".map(id => id + ': ' + document.getElementById(id).textContent).join('\\n');")
            logs = ""
            for path in (self.console_log, self.daemon_log):
                with open(path, errors="replace") as f:
                    logs += f"---- {os.path.basename(path)} (end)\n" + "".join(f.readlines()[-15:])
            raise AssertionError(f"waited {seconds} s in vain; the page shows:\n{page}\n{logs}")

    def clear_message(self):
        self.browser.execute_script(
            "const m = document.getElementById('message'); m.hidden = true; m.textContent = '';"
            "m.className = '';")

    def message(self, kind):
        """Waits for the page's next message of `kind` ("error" or "info") and returns it."""
        box = self.el("message")
        self.wait(lambda: box.is_displayed() and box.get_attribute("class") == kind
                  and box.text.strip())
        return box.text

    def set_value(self, element_id, value):
        field = self.el(element_id)
        field.clear()
        if value:
            field.send_keys(value)

    def memory(self):
        """What the memory holds, through gRPC: {category: [view ids]}."""
        out = {}
        for c in self.grpc.list_categories().categories:
            out[c.name] = [v.id for v in self.grpc.get_category(c.name).views]
        return out

    def upload(self, path, kind="pcd"):
        """Sends a frame through the page. The summary is emptied first, so that a wait for the
        answer cannot be met by the previous frame's (a loaded machine answers slowly, and the
        Recognize button ignores clicks while an upload is in flight)."""
        self.clear_message()
        self.browser.execute_script("document.getElementById('scene-summary').textContent = '';")
        self.el("frame-kind").send_keys("depth image" if kind == "depth" else "PCD file")
        self.el("frame-file").clear()
        self.el("frame-file").send_keys(path)
        self.el("recognize").click()

    def upload_frame(self):
        self.upload(os.path.join(SHARED, FRAME))
        # The summary is written once the answer is drawn.
        self.wait(lambda: "object(s) on the table" in self.el("scene-summary").text
                  and self.el("scene-picture").get_attribute("naturalWidth") not in (None, "0"))

    def shot(self, name):
        if self.screenshots:
            os.makedirs(self.screenshots, exist_ok=True)
            self.browser.save_screenshot(os.path.join(self.screenshots, name))

    def use_token(self, token):
        self.set_value("token", token)

    # --- the tests, in order ---------------------------------------------------------------

    def test_0_command_line(self):
        run = lambda *args: subprocess.run([CONSOLE, *args], capture_output=True, text=True)
        shown = run("--help")
        self.assertEqual(shown.returncode, 0)
        self.assertIn("--max-upload-mb", shown.stdout)
        for args, words in ((["--listen", "8470"], "HOST:PORT"),
                            (["--max-upload-mb", "0"], "1 to 1024"),
                            (["--timeout", "soon"], "seconds"), (["--colour"], "unknown option")):
            refused = run(*args)
            self.assertEqual(refused.returncode, 2, args)
            self.assertIn(words, refused.stderr)
        # The console's own port is taken: exit 1, saying so.
        taken = run("--listen", self.url.removeprefix("http://"))
        self.assertEqual(taken.returncode, 1)
        self.assertIn("cannot listen", taken.stderr)

    def test_1_page_needs_nothing_from_the_internet(self):
        self.assertEqual(self.browser.title, "orthonet console")
        self.wait(lambda: self.el("target").text == self.target)
        resources = self.browser.execute_script(
            "return performance.getEntriesByType('resource').map(r => r.name)"
            ".concat([location.href]);")
        self.assertTrue(all(r.startswith(self.url + "/") for r in resources), resources)
        self.assertTrue(any(r.endswith("/console.js") for r in resources), resources)
        conn = http.client.HTTPConnection("127.0.0.1", int(self.url.rsplit(":", 1)[1]), timeout=10)
        conn.request("GET", "/")
        reply = conn.getresponse()
        reply.read()
        conn.close()
        self.assertIn("default-src 'self'", reply.getheader("Content-Security-Policy"))
        # Without a token the daemon's refusal is on the page, saying what to do.
        self.assertIn("token", self.message("error"))

    def test_2_wrong_token_is_refused_and_changes_nothing(self):
        self.use_token("not-the-token")
        self.upload(os.path.join(SHARED, FRAME))
        text = self.message("error")
        self.assertIn("token", text)
        self.assertEqual(self.memory(), {})

    def test_3_frame_click_teach_and_the_answer_updates(self):
        self.use_token(MANAGE_TOKEN)
        self.upload_frame()
        rows = self.browser.find_elements(By.CSS_SELECTOR, "#objects tbody tr")
        self.assertGreaterEqual(len(rows), 2)
        self.el("object-box-1").click()
        self.wait(lambda: self.el("selected").is_displayed())
        self.set_value("category-name", "box")
        self.clear_message()
        self.el("teach").click()
        text = self.message("info")
        self.assertIn('Taught object 1 as "box"', text)
        stored = self.grpc.get_category("box").views
        self.assertEqual(len(stored), 1)
        self.assertIn(f"stored view {stored[0].id},", text)
        self.assertEqual(stored[0].client, "orthonet-console")
        self.assertEqual(stored[0].source, "teach")
        # The frame was recognized again on the new memory: object 1 is now a box.
        self.wait(lambda: self.browser.find_elements(
            By.CSS_SELECTOR, "#objects tbody tr")[0].find_elements(By.TAG_NAME, "td")[1].text
            == "box")
        self.el("object-box-1").click()
        self.shot("console_scene.png")
        # A second object, taught as another category: the Correct button's road. Its box lies
        # partly under the first's (boxes overlap in perspective); it is clicked where it shows.
        box = self.el("object-box-2")
        ActionChains(self.browser).move_to_element_with_offset(
            box, -box.size["width"] // 2 + 4, 0).click().perform()
        self.wait(lambda: self.el("selected-title").text.startswith("Object 2"))
        self.set_value("category-name", "cylinder")
        self.clear_message()
        self.el("correct").click()
        self.assertIn('Corrected object 2 as "cylinder"', self.message("info"))
        cylinder = self.grpc.get_category("cylinder").views
        self.assertEqual([v.source for v in cylinder], ["correct"])

    def test_4_bad_input_gets_a_message_and_changes_nothing(self):
        before = self.memory()
        # An empty category name.
        self.el("object-box-1").click()
        self.set_value("category-name", "")
        self.clear_message()
        self.el("teach").click()
        self.assertIn("name the object first", self.message("error"))
        # A name the daemon refuses: its own message.
        self.set_value("category-name", "no!good")
        self.clear_message()
        self.el("teach").click()
        self.assertIn("letters, digits", self.message("error"))
        # A file that is not a PCD.
        bad = os.path.join(self.dir, "notes.pcd")
        with open(bad, "w") as f:
            f.write("this is a shopping list, not a point cloud\n")
        self.upload(bad)
        self.assertIn("PCD", self.message("error"))
        # 2 GiB: the page refuses it before sending, naming the limit.
        huge = os.path.join(self.dir, "huge.pcd")
        with open(huge, "wb") as f:
            f.truncate(2 << 30)
        self.upload(huge)
        text = self.message("error")
        self.assertIn("2.0 GiB", text)
        self.assertIn("64.0 MiB", text)
        os.remove(huge)
        self.assertEqual(self.memory(), before)

    def test_5_oversized_upload_is_refused_before_it_is_read(self):
        # What a page that skipped its own check (or another HTTP client) would get.
        host, port = "127.0.0.1", int(self.url.rsplit(":", 1)[1])
        with socket.create_connection((host, port), timeout=10) as s:
            s.sendall((f"POST /api/scene HTTP/1.1\r\nHost: {host}:{port}\r\n"
                       "X-Orthonet-Console: 1\r\nContent-Type: multipart/form-data; boundary=x\r\n"
                       f"Content-Length: {2 << 30}\r\n\r\n").encode())
            reply = read_reply(s)
        self.assertIn("413", reply.split("\r\n")[0])
        self.assertIn("larger than this console accepts", reply)
        # A request from another site's page (no console header) is refused.
        conn = http.client.HTTPConnection(host, port, timeout=10)
        conn.request("POST", "/api/forget", body=json.dumps({"category": "box"}),
                     headers={"Content-Type": "application/json",
                              "Authorization": "Bearer " + MANAGE_TOKEN})
        refused = conn.getresponse()
        refused.read()
        conn.close()
        self.assertEqual(refused.status, 403)
        # A page of another name resolving to loopback (DNS rebinding) is refused too.
        conn = http.client.HTTPConnection(host, port, timeout=10)
        conn.request("POST", "/api/forget", body=json.dumps({"category": "box"}),
                     headers={"Content-Type": "application/json", "Host": "evil.example",
                              "X-Orthonet-Console": "1",
                              "Authorization": "Bearer " + MANAGE_TOKEN})
        rebound = conn.getresponse()
        self.assertEqual(rebound.status, 403)
        self.assertIn("addressed to", json.loads(rebound.read())["error"])
        conn.close()
        self.assertIn("box", self.memory())

    def test_5b_a_stream_keeps_its_objects_tracks(self):
        self.set_value("stream", "desk")
        tracks = []
        for _ in range(2):
            self.upload_frame()
            rows = self.browser.find_elements(By.CSS_SELECTOR, "#objects tbody tr")
            tracks.append([r.find_elements(By.TAG_NAME, "td")[4].text for r in rows])
        self.assertEqual(tracks[0], tracks[1])
        self.assertTrue(all(t.startswith("desk/") for t in tracks[0]), tracks)
        self.set_value("stream", "")

    def test_5c_following_a_robots_stream(self):
        # The robot sends its frames to the daemon (another mOSD frame than the uploads'); the
        # page follows the stream by its name.
        with open(os.path.join(SHARED, "datasets/mosd/learn/learn1.pcd"), "rb") as f:
            frame = orthonet.pb.PointCloud(pcd=f.read())
        self.grpc.recognize_scene(frame, stream_id="robot-cam")
        self.set_value("follow-stream", "robot-cam")
        self.el("follow").click()
        self.wait(lambda: self.el("follow-state").text.startswith('frame 1 of "robot-cam"'))
        self.wait(lambda: self.el("scene-picture").get_attribute("naturalWidth") not in (None, "0"))
        self.el("object-box-1").click()
        self.set_value("category-name", "cylinder")
        self.clear_message()
        self.el("teach").click()
        self.assertIn("The stream's next frame is answered with it", self.message("info"))
        self.assertEqual(len(self.grpc.get_category("cylinder").views), 2)
        self.grpc.recognize_scene(frame, stream_id="robot-cam")
        self.wait(lambda: self.el("follow-state").text.startswith('frame 2 of "robot-cam"'))
        first = self.browser.find_elements(By.CSS_SELECTOR, "#objects tbody tr")[0]
        self.assertEqual(first.find_elements(By.TAG_NAME, "td")[1].text, "cylinder")
        # A robot's depth image is drawn too (a DepthImage, not a file).
        rows = table_depth()
        depth = orthonet.pb.DepthImage(
            width=320, height=240, encoding="16UC1", fx=260, fy=260, cx=160, cy=120,
            data=b"".join(struct.pack(f"<{len(r)}H", *r) for r in rows))
        self.grpc.recognize_scene(orthonet.pb.PointCloud(depth=depth), stream_id="robot-depth")
        self.el("follow").click()  # stop
        self.set_value("follow-stream", "robot-depth")
        self.el("follow").click()
        self.wait(lambda: self.el("follow-state").text.startswith('frame 1 of "robot-depth"'))
        self.wait(lambda: self.el("scene-summary").text.startswith("1 object(s)"))
        self.assertTrue(self.el("scene-picture").is_displayed())
        self.el("follow").click()
        # A stream nobody sends: the daemon's NOT_FOUND names the streams it has.
        self.set_value("follow-stream", "nobody")
        self.clear_message()
        self.el("follow").click()
        text = self.message("error")
        self.assertIn("robot-cam", text)
        self.el("follow").click()

    def test_6_depth_image_upload(self):
        path = os.path.join(self.dir, "table.png")
        depth_png(path)
        self.el("frame-kind").send_keys("depth image")
        for k, v in (("fx", "260"), ("fy", "260"), ("cx", "160"), ("cy", "120")):
            self.set_value(k, v)
        self.upload(path, kind="depth")
        self.wait(lambda: "object(s) on the table" in self.el("scene-summary").text
                  and self.el("scene-summary").text.startswith("1 "))
        # Intrinsics that are not numbers: said so, nothing sent.
        self.set_value("fx", "wide")
        self.upload(path, kind="depth")
        self.assertIn("fx", self.message("error"))
        self.el("frame-kind").send_keys("PCD file")

    def test_7_memory_page_thumbnails_rename_and_delete(self):
        self.el("tab-memory").click()
        self.wait(lambda: len(self.browser.find_elements(By.CSS_SELECTOR, "#categories tbody tr")) == 2)
        row = [r for r in self.browser.find_elements(By.CSS_SELECTOR, "#categories tbody tr")
               if r.find_elements(By.TAG_NAME, "td")[0].text == "box"][0]
        # Its objects, as the calibrated unknown counts them (CategoryInfo.objects).
        box = self.grpc.get_category("box")
        self.assertGreater(box.category.objects, 0)
        self.assertEqual(row.find_elements(By.TAG_NAME, "td")[2].text, str(box.category.objects))
        row.click()
        box_view = self.grpc.get_category("box").views[0].id
        self.wait(lambda: len(self.browser.find_elements(By.CSS_SELECTOR, f"#view-{box_view} .thumbs img")) == 3)
        self.wait(lambda: all(int(i.get_attribute("naturalWidth")) > 0 for i in
                              self.browser.find_elements(By.CSS_SELECTOR, ".thumbs img")))
        self.shot("console_memory.png")
        # An empty new name: a message, nothing renamed.
        self.set_value("new-name", "")
        self.clear_message()
        self.el("rename").click()
        self.assertIn("new name", self.message("error"))
        # Rename, confirmed: ListCategories shows it.
        self.set_value("new-name", "crate")
        self.el("rename").click()
        WebDriverWait(self.browser, 10).until(expected_conditions.alert_is_present())
        self.browser.switch_to.alert.accept()
        self.assertIn('Renamed "box" to "crate"', self.message("info"))
        names = [c.name for c in self.grpc.list_categories().categories]
        self.assertEqual(names, ["crate", "cylinder"])
        # Forget, not confirmed: nothing happens.
        before = self.memory()
        self.el("forget").click()
        WebDriverWait(self.browser, 10).until(expected_conditions.alert_is_present())
        self.browser.switch_to.alert.dismiss()
        time.sleep(0.5)
        self.assertEqual(self.memory(), before)
        # Delete crate's only view, confirmed: the category goes with it.
        self.clear_message()
        self.el(f"view-{box_view}").find_element(By.TAG_NAME, "button").click()
        WebDriverWait(self.browser, 10).until(expected_conditions.alert_is_present())
        self.browser.switch_to.alert.accept()
        self.assertIn("the category is gone", self.message("info"))
        self.assertEqual(list(self.memory()), ["cylinder"])

    def test_8_health_page_and_a_daemon_that_is_down(self):
        self.el("tab-health").click()
        self.wait(lambda: len(self.browser.find_elements(By.CSS_SELECTOR, "#health-methods tbody tr")) > 3)
        methods = [r.find_elements(By.TAG_NAME, "td")[0].text
                   for r in self.browser.find_elements(By.CSS_SELECTOR, "#health-methods tbody tr")]
        self.assertIn("RecognizeScene", methods)
        self.assertIn("sqlite", self.el("health-memory").text)
        self.shot("console_health.png")
        before = self.memory()
        self.clear_message()
        self.daemon.terminate()
        self.daemon.wait(30)
        text = self.message("error")
        self.assertIn("cannot reach orthonetd at " + self.target, text)
        self.assertEqual(self.el("daemon-state").text, "daemon down")
        # Back up: the page recovers by itself and the memory is as it was (asked on a new
        # channel: the old one's first call may still meet the stopped daemon's closed socket).
        self.start_daemon()
        self.wait(lambda: self.el("daemon-state").text == "daemon up")
        self.grpc.close()
        type(self).grpc = orthonet.Client(self.target, timeout=60, token=MANAGE_TOKEN)
        self.assertEqual(self.memory(), before)


if __name__ == "__main__":
    ORTHONETD, CONSOLE, SHARED = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
    unittest.main(argv=sys.argv[:1], verbosity=2)
