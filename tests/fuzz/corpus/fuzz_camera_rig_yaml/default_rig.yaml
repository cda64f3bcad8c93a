# topspin camera calibration (docs/calibration-format.md). Table frame: x along the
# table (0 at the robot's end), y across, z up from the playing surface; metres.
format: topspin-camera-rig
version: 1
cameras:
  - id: "cam0"
    description: "Chameleon3-like CM3-U3-13Y3C, 1/2\" 4.8 um pixels, 6 mm lens (simulated)"
    image_size: [1280, 1024]
    fps: 150
    exposure_s: 0.002
    intrinsics:
      fx: 1250
      fy: 1250
      cx: 641.3
      cy: 509.2
      distortion: [-0.112, 0.094, 0.00041, -0.00027, 0]  # k1, k2, p1, p2, k3
    table_from_camera:
      translation_m: [-1.6, 2.4, 1.99]
      rotation:  # row-major; columns are the camera's x, y, z axes in the table frame
        - [-0.6285199625897858, -0.33013409566217805, 0.7042543116711819]
        - [-0.7777934537048601, 0.2667750267977196, -0.5690943932696418]
        - [0, -0.9054515801291596, -0.4244495683136079]
  - id: "cam1"
    description: "Chameleon3-like CM3-U3-13Y3C, 1/2\" 4.8 um pixels, 6 mm lens (simulated)"
    image_size: [1280, 1024]
    fps: 150
    exposure_s: 0.002
    intrinsics:
      fx: 1250
      fy: 1250
      cx: 636.9
      cy: 512.9
      distortion: [-0.108, 0.087, -0.00033, 0.00018, 0]  # k1, k2, p1, p2, k3
    table_from_camera:
      translation_m: [-1.6, -2.4, 1.99]
      rotation:  # row-major; columns are the camera's x, y, z axes in the table frame
        - [0.6285199625897858, -0.33013409566217805, 0.7042543116711819]
        - [-0.7777934537048601, -0.2667750267977196, 0.5690943932696418]
        - [0, -0.9054515801291596, -0.4244495683136079]
  - id: "cam2"
    description: "Chameleon3-like CM3-U3-13Y3C, 1/2\" 4.8 um pixels, 6 mm lens (simulated)"
    image_size: [1280, 1024]
    fps: 150
    exposure_s: 0.002
    intrinsics:
      fx: 1250
      fy: 1250
      cx: 640.4
      cy: 514.6
      distortion: [-0.115, 0.101, 0.00022, 0.00035, 0]  # k1, k2, p1, p2, k3
    table_from_camera:
      translation_m: [4.34, 2.4, 1.99]
      rotation:  # row-major; columns are the camera's x, y, z axes in the table frame
        - [-0.6285199625897859, 0.33013409566217805, -0.7042543116711818]
        - [0.7777934537048601, 0.26677502679771964, -0.5690943932696418]
        - [0, -0.9054515801291596, -0.4244495683136079]
  - id: "cam3"
    description: "Chameleon3-like CM3-U3-13Y3C, 1/2\" 4.8 um pixels, 6 mm lens (simulated)"
    image_size: [1280, 1024]
    fps: 150
    exposure_s: 0.002
    intrinsics:
      fx: 1250
      fy: 1250
      cx: 638.3
      cy: 510.8
      distortion: [-0.105, 0.083, -0.00029, -0.00041, 0]  # k1, k2, p1, p2, k3
    table_from_camera:
      translation_m: [4.34, -2.4, 1.99]
      rotation:  # row-major; columns are the camera's x, y, z axes in the table frame
        - [0.6285199625897859, 0.33013409566217805, -0.7042543116711818]
        - [0.7777934537048601, -0.26677502679771964, 0.5690943932696418]
        - [0, -0.9054515801291596, -0.4244495683136079]
  - id: "overhead"
    description: "Grasshopper3-like GS3-U3-23S6C, 1920x400 region, 5.86 um pixels, 12 mm lens (simulated)"
    image_size: [1920, 400]
    fps: 380
    exposure_s: 0.00025
    intrinsics:
      fx: 2048
      fy: 2048
      cx: 959.5
      cy: 20
      distortion: [-0.032, 0.011, 0, 0, 0]  # k1, k2, p1, p2, k3
    table_from_camera:
      translation_m: [1.37, 0, 2.1]
      rotation:  # row-major; columns are the camera's x, y, z axes in the table frame
        - [0, 1, 0]
        - [1, 0, 0]
        - [0, 0, -1]
