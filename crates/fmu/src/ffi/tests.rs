//! The C functions' own checks: the hosts' resource URIs, the resource file's refusals, and an
//! instance's life through them.

use super::step::*;
use super::variables::*;
use super::*;

#[test]
fn resource_uris_of_the_hosts_become_paths() {
    let p = |u: &str| uri_to_path(u).map(|p| p.display().to_string());
    assert_eq!(
        p("file:///tmp/a/resources").as_deref(),
        Some("/tmp/a/resources")
    );
    assert_eq!(p("file:/tmp/a").as_deref(), Some("/tmp/a"));
    assert_eq!(p("file://localhost/tmp/a").as_deref(), Some("/tmp/a"));
    assert_eq!(
        p("file:///tmp/with%20space/r").as_deref(),
        Some("/tmp/with space/r")
    );
    assert_eq!(
        p("file:///C:/fmu/resources").as_deref(),
        Some("C:/fmu/resources")
    );
    assert_eq!(p("http://example.org/r"), None);
    assert_eq!(p("file://server/share"), None);
    assert_eq!(p("file:///bad%2"), None);
    assert_eq!(p("file:///bad%zz"), None);
}

#[test]
fn instantiation_refuses_another_guid_model_exchange_and_a_missing_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let spec = FmuSpec {
        guid: "{g}".into(),
        model_name: "lin".into(),
        damper: crate::spec::FmuDamper::Linear { c_n_s_m: 1000.0 },
        rtol: 1e-6,
    };
    std::fs::write(
        dir.join(RESOURCE_FILE),
        serde_json::to_string(&spec).unwrap(),
    )
    .unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    let instantiate = |kind: c_int, guid: &CStr, uri: &CStr| {
        // SAFETY: valid strings, no callbacks.
        unsafe {
            fmi2Instantiate(
                c"t".as_ptr(),
                kind,
                guid.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        }
    };
    assert!(instantiate(FMI2_COSIMULATION, c"{other}", &uri).is_null());
    assert!(instantiate(0, c"{g}", &uri).is_null());
    assert!(instantiate(FMI2_COSIMULATION, c"{g}", c"file:///nonexistent").is_null());
    let c = instantiate(FMI2_COSIMULATION, c"{g}", &uri);
    assert!(!c.is_null());
    // SAFETY: a live instance and valid arrays.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let (vr, v) = ([crate::spec::VR_V], [0.5]);
        assert_eq!(fmi2SetReal(c, vr.as_ptr(), 1, v.as_ptr()), FMI2_OK);
        let mut f = [0.0];
        let vf = [crate::spec::VR_F];
        assert_eq!(fmi2GetReal(c, vf.as_ptr(), 1, f.as_mut_ptr()), FMI2_OK);
        assert_eq!(f[0], 500.0);
        // a null array is an error, not a crash
        assert_eq!(
            fmi2GetReal(c, std::ptr::null(), 1, f.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 5.0, 1e-3, 1), FMI2_ERROR);
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(c, 2, &mut t), FMI2_OK);
        assert_eq!(t, 1e-3);
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        fmi2FreeInstance(c);
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1), FMI2_ERROR);
    }
}

#[test]
fn a_bad_resource_is_refused_with_its_kind_and_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let uri = format!("file://{}", dir.display());
    let file = dir.join(RESOURCE_FILE);
    assert!(matches!(
        load_spec("http://host/r", "{g}"),
        Err(FmuError::ResourceUri { uri }) if uri == "http://host/r"
    ));
    let e = load_spec(&uri, "{g}").unwrap_err();
    assert!(
        matches!(&e, FmuError::ReadResource { path, cause }
            if *path == file && cause.kind() == std::io::ErrorKind::NotFound),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with(&file.display().to_string()),
        "{e}"
    );
    std::fs::write(&file, "{").unwrap();
    assert!(matches!(
        load_spec(&uri, "{g}"),
        Err(FmuError::ResourceJson { .. })
    ));
    let spec = |c_n_s_m: f64| FmuSpec {
        guid: "{g}".into(),
        model_name: "lin".into(),
        damper: crate::spec::FmuDamper::Linear { c_n_s_m },
        rtol: 1e-6,
    };
    std::fs::write(&file, serde_json::to_string(&spec(1000.0)).unwrap()).unwrap();
    let e = load_spec(&uri, "{other}").unwrap_err();
    assert!(
        matches!(&e, FmuError::WrongGuid { guid, found, .. } if guid == "{other}" && found == "{g}"),
        "{e:?}"
    );
    std::fs::write(&file, serde_json::to_string(&spec(-5.0)).unwrap()).unwrap();
    let e = load_spec(&uri, "{g}").unwrap_err();
    assert!(
        matches!(&e, FmuError::ResourceDamper { cause, .. } if cause.value == "-5"),
        "{e:?}"
    );
    assert!(e.to_string().contains(": damper parameter `"), "{e}");
    std::fs::write(&file, serde_json::to_string(&spec(1000.0)).unwrap()).unwrap();
    assert_eq!(load_spec(&uri, "{g}").unwrap(), spec(1000.0));
}
