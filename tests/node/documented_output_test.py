#!/usr/bin/env python3
"""documented_output.py on small made-up pages: what it must accept and what it must refuse."""
import pathlib
import subprocess
import sys
import tempfile
import unittest

HERE = pathlib.Path(__file__).resolve().parent
PAGE = '''Teach:

```sh grpcurl
grpcurl -d '{}' localhost:50051 orthonet.v1.Recognizer/Teach
```

```
{
  "storedViews": 1,
  "viewIds": [
    "4"
  ],
  "pose": {
    ...
  },
  "viewId": "fe751c29357983497960989ad3f54acc",
  "encoderFingerprint": "cnn/v1/... /frames=all-signs",
  "distance": 657.3915,
  "createdAt": "1797178946"
}
```
'''
PRINTED = '''{
  "stored_views": 1,
  "view_ids": [
    "4"
  ],
  "pose": {
    "position": {
      "x": 1
    }
  },
  "view_id": "0123456789abcdef0123456789abcdef",
  "encoder_fingerprint": "cnn/v1/model=x/frames=all-signs",
  "distance": 657.39,
  "created_at": "1800000000"
}
'''


def compare(printed):
    with tempfile.TemporaryDirectory() as d:
        page = pathlib.Path(d) / 'page.md'
        page.write_text(PAGE)
        out = pathlib.Path(d) / 'out'
        out.mkdir()
        (out / '3.txt').write_text(printed)
        return subprocess.run([sys.executable, str(HERE / 'documented_output.py'), str(page),
                               str(out)], capture_output=True, text=True).returncode


class DocumentedOutput(unittest.TestCase):
    def test_the_same_answer_in_the_other_spelling_with_other_ids_and_times_matches(self):
        self.assertEqual(compare(PRINTED), 0)

    def test_another_stored_view_id_fails(self):
        self.assertEqual(compare(PRINTED.replace('"4"', '"5"')), 1)

    def test_a_field_the_page_does_not_show_fails(self):
        self.assertEqual(compare(PRINTED.replace('"stored_views": 1,',
                                                 '"stored_views": 1,\n  "memory_version": "1",')), 1)

    def test_a_distance_off_by_more_than_a_percent_fails(self):
        self.assertEqual(compare(PRINTED.replace('657.39', '700.1')), 1)

    def test_a_page_with_no_documented_output_fails(self):
        with tempfile.TemporaryDirectory() as d:
            page = pathlib.Path(d) / 'page.md'
            page.write_text(PAGE.split('```\n\n```')[0] + '```\n')
            result = subprocess.run([sys.executable, str(HERE / 'documented_output.py'),
                                     str(page), d], capture_output=True, text=True)
            self.assertEqual(result.returncode, 1)
            self.assertIn('no grpcurl block', result.stdout)

    def test_a_block_that_did_not_run_fails(self):
        with tempfile.TemporaryDirectory() as d:
            page = pathlib.Path(d) / 'page.md'
            page.write_text(PAGE)
            result = subprocess.run([sys.executable, str(HERE / 'documented_output.py'),
                                     str(page), d], capture_output=True, text=True)
            self.assertEqual(result.returncode, 1)


if __name__ == '__main__':
    unittest.main()
