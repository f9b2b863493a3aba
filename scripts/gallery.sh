#!/bin/sh
# The README's gallery: the 34 Khronos sample models of ../shared/gltf-samples (the 21 of
# MANIFEST.md, then the 13 of EXTENDED.md, Fox at t = 1 s of its first animation), each lit by the
# HDR sky of tests/data/reference/sky_env.exr (its sun high behind the default camera, to the right),
# as product shots: 192 x 192, 256 samples per pixel, PBR Neutral tone mapping, into
# docs/gallery/env/. Usage: scripts/gallery.sh [SAMPLES_DIR] [PATHWAVE]
set -eu
samples=${1:-../shared/gltf-samples}
pathwave=${2:-target/release/pathwave}
out=docs/gallery/env
mkdir -p "$out"
for model in \
    2CylinderEngine/glTF-Binary/2CylinderEngine.glb \
    Avocado/glTF/Avocado.gltf \
    Box/glTF-Binary/Box.glb \
    BoxInterleaved/glTF-Binary/BoxInterleaved.glb \
    BoxTextured/glTF-Binary/BoxTextured.glb \
    BoxVertexColors/glTF-Binary/BoxVertexColors.glb \
    Cameras/glTF-Embedded/Cameras.gltf \
    CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb \
    DamagedHelmet/glTF-Binary/DamagedHelmet.glb \
    Duck/glTF-Binary/Duck.glb \
    EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb \
    LightsPunctualLamp/glTF/LightsPunctualLamp.gltf \
    MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb \
    NormalTangentTest/glTF-Binary/NormalTangentTest.glb \
    OrientationTest/glTF-Binary/OrientationTest.glb \
    SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf \
    Suzanne/glTF/Suzanne.gltf \
    TextureCoordinateTest/glTF-Binary/TextureCoordinateTest.glb \
    TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb \
    Triangle/glTF-Embedded/Triangle.gltf \
    TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf \
    ToyCar/glTF/ToyCar.gltf \
    SheenChair/glTF/SheenChair.gltf \
    GlamVelvetSofa/glTF-Binary/GlamVelvetSofa.glb \
    SheenCloth/glTF/SheenCloth.gltf \
    ClearCoatTest/glTF-Binary/ClearCoatTest.glb \
    SpecularTest/glTF-Binary/SpecularTest.glb \
    TransmissionTest/glTF-Binary/TransmissionTest.glb \
    AttenuationTest/glTF-Binary/AttenuationTest.glb \
    IridescenceLamp/glTF/IridescenceLamp.gltf \
    StainedGlassLamp/glTF/StainedGlassLamp.gltf \
    Avocado/glTF-Quantized/Avocado.gltf \
    Fox/glTF-Binary/Fox.glb \
    CesiumMan/glTF-Binary/CesiumMan.glb
do
    name=$(basename "$model" | sed 's/\.[a-z]*$//')
    time=0
    case "$model" in
        Fox/*) time=1 ;;
        */glTF-Quantized/*) name="${name}Quantized" ;;
    esac
    "$pathwave" render "$samples/$model" --environment tests/data/reference/sky_env.exr \
        --time "$time" --width 192 --height 192 --spp 256 -o "$out/$name.png"
done
