//! The reflected types a glTF scene holds, registered by hand.
//!
//! Bevy copies a loaded scene into the world by reflection, so every component in it must be
//! in the type registry. Bevy's default features register them all on their own
//! (`reflect_auto_register`); this example turns Bevy's default features off to keep its build
//! small and free of system headers, and lists here what the glTF loader puts in a scene of a
//! face (nodes, meshes with morph targets, materials, lights, cameras, skins).

use bevy::camera::primitives::Aabb;
use bevy::camera::visibility::{DynamicSkinnedMeshBounds, NoFrustumCulling, VisibilityClass};
use bevy::gltf::{
    GltfExtras, GltfMaterialExtras, GltfMaterialName, GltfMeshExtras, GltfMeshName,
    GltfSceneExtras, GltfSceneName,
};
use bevy::mesh::morph::MeshMorphWeights;
use bevy::mesh::skinning::SkinnedMesh;
use bevy::prelude::*;
use bevy::transform::components::TransformTreeChanged;

/// Registers the components of a glTF face's scene.
pub struct SceneTypesPlugin;

impl Plugin for SceneTypesPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Name>()
            .register_type::<ChildOf>()
            .register_type::<Children>()
            .register_type::<Transform>()
            .register_type::<GlobalTransform>()
            .register_type::<TransformTreeChanged>()
            .register_type::<Visibility>()
            .register_type::<InheritedVisibility>()
            .register_type::<ViewVisibility>()
            .register_type::<VisibilityClass>()
            .register_type::<NoFrustumCulling>()
            .register_type::<DynamicSkinnedMeshBounds>()
            .register_type::<Aabb>()
            .register_type::<Mesh3d>()
            .register_type::<MeshMaterial3d<StandardMaterial>>()
            .register_type::<MorphWeights>()
            .register_type::<MeshMorphWeights>()
            .register_type::<SkinnedMesh>()
            .register_type::<GltfExtras>()
            .register_type::<GltfSceneExtras>()
            .register_type::<GltfSceneName>()
            .register_type::<GltfMeshExtras>()
            .register_type::<GltfMeshName>()
            .register_type::<GltfMaterialExtras>()
            .register_type::<GltfMaterialName>()
            .register_type::<DirectionalLight>()
            .register_type::<PointLight>()
            .register_type::<SpotLight>()
            .register_type::<Camera>()
            .register_type::<Camera3d>()
            .register_type::<Projection>();
    }
}
