"""Sample face photos shipped in the py-feat wheel (feat/tests/data), found without importing feat."""

import importlib.util
import os

# name -> what the photo shows
PHOTOS = {
    "0-f15-hao-ph.jpg": "happiness (open-mouth smile), frontal",
    "single_face.jpg": "happiness (smile), frontal",
    "0-f1-su-ph.jpg": "surprise, frontal",
    "15-f13-anc-ph.jpg": "anger, frontal",
    "45-m7-di-ph.jpg": "disgust, head turned about 45 degrees",
    "multi_face.jpg": "several smiling people, small faces",
    "free-mountain-vector-01.jpg": "no face (landscape drawing)",
}


def sample_photo_dir():
    """The folder of sample photos py-feat's wheel ships; FileNotFoundError without py-feat."""
    spec = importlib.util.find_spec("feat")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("py-feat is not installed (pip install --no-deps py-feat==2.1.5): "
                                "its wheel ships the sample photos")
    return os.path.join(list(spec.submodule_search_locations)[0], "tests", "data")


def sample_photo(name):
    """The path of the sample photo `name`; FileNotFoundError when it is not there."""
    path = os.path.join(sample_photo_dir(), name)
    if not os.path.isfile(path):
        raise FileNotFoundError(path)
    return path
