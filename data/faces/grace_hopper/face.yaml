image: face.png
landmarks: landmarks.npy
width: 640
height: 480
n_landmarks: 478
landmark_model: mediapipe 0.10.21 solutions.face_mesh (refine_landmarks=True)
source: 'matplotlib sample data grace_hopper.jpg (mpl-data/sample_data); original:
  US Navy official portrait of Commodore Grace M. Hopper, 1984'
license: public domain (work of the U.S. federal government / U.S. Navy)
framing:
  face_width: 0.36
  center_y: 0.5
  affine_photo_to_frame:
  - - 1.25914
    - 0.0
    - -13.039991
  - - 0.0
    - 1.25914
    - -53.294129
made: '2026-12-13T03:49:51Z'
made_by: scripts/make_face_twin (borfeo_ros.simface.twin)
