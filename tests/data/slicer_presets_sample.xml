<?xml version="1.0" encoding="utf-8"?>
<!-- A small presets file in 3D Slicer's format, written for this project's tests (values of our own). -->
<MRMLScene version="Slicer4.4.0">
  <VolumeProperty selected="false" hideFromEditors="false" name="Test Bone Ivory" userTags="" interpolation="1"
    shade="1" ambient="0.2" diffuse="0.8" specular="0.3" specularPower="16"
    scalarOpacity="10 -1024 0 150 0 250 0.2 700 0.9 3071 1"
    gradientOpacity="4 0 1 255 1"
    colorTransfer="16 -1024 0 0 0 150 0.55 0.25 0.15 400 0.9 0.82 0.66 3071 1 1 0.95"/>
  <VolumeProperty selected="false" hideFromEditors="false" name="Test Soft, flat" userTags="" interpolation="1"
    shade="0"
    scalarOpacity="8 -1024 0 -200 0 40 0.05 200 0"
    gradientOpacity="4 0 1 255 1"
    colorTransfer="12 -1024 0 0 0 -100 0.8 0.5 0.4 100 0.9 0.3 0.3"/>
</MRMLScene>
