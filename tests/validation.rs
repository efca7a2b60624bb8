//! The validation oracle: it must catch real violations (so it can fail), and the
//! renderer must pass it.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use ash::vk;
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings};
use marcher::testing::{sphere_on_ground, validated};
use marcher::vk::{submit_once, Binding, Buffer, BufferDesc, ComputePipeline};

#[test]
fn recorder_catches_invalid_usage() {
    let Some(ctx) = validated() else { return };
    let device = ctx.renderer().device();
    // A buffer with no usage flags violates VUID-VkBufferCreateInfo-usage-requiredbitmask.
    let info = vk::BufferCreateInfo::default().size(256).usage(vk::BufferUsageFlags::empty());
    // SAFETY: a valid device; the bad create info is the point of the test.
    let result = unsafe { device.raw().create_buffer(&info, None) };
    if let Ok(buffer) = result {
        // SAFETY: created just above, unused.
        unsafe { device.raw().destroy_buffer(buffer, None) };
    }
    let messages = ctx.take_messages();
    assert!(
        messages.iter().any(|m| m.severity == "ERROR" && m.id.contains("usage")),
        "expected a usage error, got {messages:?}"
    );
}

#[test]
fn recorder_catches_objects_alive_at_destruction() {
    let Some(ctx) = validated() else { return };
    let device = ctx.renderer().device();
    let info = vk::BufferCreateInfo::default().size(256).usage(vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: valid device and create info; the buffer is leaked on purpose.
    let leaked = unsafe { device.raw().create_buffer(&info, None) }.expect("create buffer");
    device.set_name(leaked, "leaked on purpose");
    let messages = ctx.finish();
    assert!(
        messages.iter().any(|m| m.severity == "ERROR" && m.text.contains("has not been destroyed")),
        "expected a leak report at vkDestroyDevice, got {messages:?}"
    );
}

#[test]
fn recorder_catches_a_synchronization_hazard() {
    let Some(ctx) = validated() else { return };
    let device = ctx.renderer().device();
    // The camera probe writes its output buffer; copying from it with no barrier
    // is a read-after-write hazard that only synchronization validation reports.
    let words = marcher::shaders::spirv("camera_probe.comp", "").expect("embedded probe");
    let types = [
        vk::DescriptorType::UNIFORM_BUFFER,
        vk::DescriptorType::STORAGE_BUFFER,
        vk::DescriptorType::STORAGE_BUFFER,
        vk::DescriptorType::UNIFORM_BUFFER,
    ];
    let pipeline = ComputePipeline::new(device, &words, &types, &[], "hazard probe").expect("pipeline");
    let ubo = Buffer::new(device, &BufferDesc::upload(256, vk::BufferUsageFlags::UNIFORM_BUFFER), "ubo")
        .expect("ubo");
    let input =
        Buffer::new(device, &BufferDesc::upload(64, vk::BufferUsageFlags::STORAGE_BUFFER), "in").expect("in");
    let output = Buffer::new(
        device,
        &BufferDesc::gpu_only(64, vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC),
        "out",
    )
    .expect("out");
    let dest = Buffer::new(device, &BufferDesc::readback(64), "dest").expect("dest");
    let set = pipeline
        .bind(
            device,
            &[
                Binding::Uniform(&ubo),
                Binding::Storage(&input),
                Binding::Storage(&output),
                Binding::Uniform(&ubo),
            ],
            "set",
        )
        .expect("set");
    // The safe recording API still lets a barrier be left out: the copy reads
    // what the dispatch wrote with nothing between them.
    submit_once(device, "hazard", |rec| {
        rec.dispatch(&pipeline, &set, [1, 1, 1])?;
        rec.copy_buffer(&output, &dest, 0, 64)
    })
    .expect("submit");
    let messages = ctx.take_messages();
    assert!(
        messages.iter().any(|m| m.id.contains("SYNC-HAZARD-READ")),
        "expected a read-after-write hazard, got {messages:?}"
    );
}

#[test]
fn every_bundled_scene_renders_cleanly() {
    let Some(ctx) = validated() else { return };
    let names: Vec<&str> = bundled_scenes().iter().map(|s| s.name).collect();
    for name in marcher::testing::PROMISED_SCENES {
        assert!(names.contains(&name), "{name} is not bundled");
    }
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        for time in [0.0, 1.3] {
            let settings = RenderSettings { time, ..RenderSettings::new(96, 54) };
            let frame = ctx.renderer().render(&scene, &settings).expect("render");
            assert_eq!(frame.pixels.len(), 96 * 54, "{}", info.name);
            assert!(frame.step_stats().total > 0, "{}: no steps taken", info.name);
            assert!(frame.color.iter().flatten().all(|v| v.is_finite()), "{}: non-finite colour", info.name);
        }
    }
    // Dropping ctx destroys everything and fails on any recorded message.
}

#[test]
fn odd_sizes_and_a_single_pixel_render_cleanly() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("test scene");
    for (w, h) in [(1, 1), (13, 7), (8, 8), (9, 65)] {
        let frame = ctx.renderer().render(&scene, &RenderSettings::new(w, h)).expect("render");
        assert_eq!(frame.color.len(), (w * h) as usize);
        assert!(frame.color.iter().all(|c| c.iter().all(|v| v.is_finite())), "{w}x{h}: non-finite colour");
    }
}

/// The renderer keeps a frame's output buffers for the next frame of the same
/// size and pipeline: a frame drawn into buffers another frame has filled is
/// the frame drawn into fresh ones, and the reuse passes synchronization
/// validation.
#[test]
fn frames_in_reused_buffers_match_frames_in_fresh_ones() {
    let Some(ctx) = validated() else { return };
    let renderer = ctx.renderer();
    let lecture = CompiledScene::bundled("lecture").expect("bundled");
    let spheres = CompiledScene::bundled("spheres").expect("bundled");
    let compute = RenderSettings::new(64, 36);
    let fragment = RenderSettings { pipeline: marcher::render::PipelineKind::Fragment, ..compute.clone() };
    let small = RenderSettings::new(48, 27);
    let first = [&lecture, &spheres].map(|s| renderer.render(s, &compute).expect("render"));
    assert!(first[0].color != first[1].color, "the two scenes must differ for this test to mean anything");
    for (scene, settings) in
        [(&spheres, &fragment), (&lecture, &small), (&spheres, &small), (&lecture, &fragment)]
    {
        renderer.render(scene, settings).expect("render");
    }
    for (scene, want) in [&lecture, &spheres, &lecture].into_iter().zip([&first[0], &first[1], &first[0]]) {
        let again = renderer.render(scene, &compute).expect("render");
        assert!(again.color == want.color, "{}: colour differs in reused buffers", scene.name);
        assert!(again.pixels.iter().zip(&want.pixels).all(|(a, b)| a.own() == b.own()), "{}", scene.name);
    }
}

/// The layer's best-practices checks find nothing to say about a frame in
/// either pipeline, with the cone pre-pass, with a height-map texture uploaded,
/// or about a probe dispatch (the one message suppressed, and why, is in
/// src/vk/debug.rs). Dropping the context fails the test on any message.
#[test]
fn best_practices_checks_report_nothing() {
    use marcher::render::PipelineKind;
    let Some(ctx) = marcher::testing::validated_with(marcher::vk::Validation::BestPractices) else { return };
    let r = ctx.renderer();
    let lecture = CompiledScene::bundled("lecture").expect("bundled");
    for pipeline in [PipelineKind::Compute, PipelineKind::Fragment] {
        for cone in [false, true] {
            let frame =
                r.render(&lecture, &RenderSettings { pipeline, cone, ..RenderSettings::new(160, 90) });
            assert_eq!(frame.expect("renders").pixels.len(), 160 * 90);
        }
    }
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let text =
        "height_field image=\"terrain.png\" size=(4, 4) height=1\ncamera eye=(0, 4, 6) look_at=(0, 0, 0)";
    let terrain = marcher::scene::parse(text, "terrain.scene").expect("parses");
    let file = docs.join("terrain.scene").display().to_string();
    let terrain = CompiledScene::from_scene(terrain, "terrain", &file, None).expect("compiles");
    let frame = r.render(&terrain, &RenderSettings::new(64, 36)).expect("renders");
    assert!(frame.pixels.iter().any(|p| p.depth.is_finite()), "the terrain shows");
    let probe = r.probe_map(&lecture, &RenderSettings::new(8, 8), &[[0.0, 1.0, 0.0]]).expect("probe");
    assert_eq!(probe.len(), 1);
    let messages = ctx.take_messages();
    assert!(messages.is_empty(), "{messages:?}");
}
