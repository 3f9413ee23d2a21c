//! Upload with verification: [`upload_and_verify`] uploads, downloads the
//! mission again and compares it item by item ([`compare_missions`]).

use crate::link::connection::Link;
use crate::link::driver::{
    download_as, no_progress, upload_mission_with_progress, DownloadReport, UploadReport,
};
use crate::link::error::LinkError;
use crate::link::operation::{Operation, Progress};
use crate::link::transfer::TransferConfig;
use crate::mission::{Autopilot, MissionItem};

/// What an upload followed by a verification download did.
#[derive(Debug, Clone, PartialEq)]
pub struct VerifyReport {
    /// The upload.
    pub upload: UploadReport,
    /// The verification download.
    pub download: DownloadReport,
    /// Items compared (all, or all but the home item 0 on ArduPilot).
    pub compared: usize,
    /// Whether item 0 was left out as ArduPilot's home.
    pub home_skipped: bool,
}

/// Uploads, downloads again and compares item by item ([`MissionItem::same_as`]);
/// on ArduPilot item 0 (home, which the vehicle rewrites) is not compared.
pub async fn upload_and_verify(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
) -> Result<VerifyReport, LinkError> {
    upload_and_verify_with_progress(link, items, cfg, &mut no_progress).await
}

/// [`upload_and_verify`] reporting progress (upload, then verification download).
pub async fn upload_and_verify_with_progress(
    link: &Link,
    items: &[MissionItem],
    cfg: &TransferConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<VerifyReport, LinkError> {
    let upload = upload_mission_with_progress(link, items, cfg, progress).await?;
    // The read-back starts from the round trip the upload measured (the link
    // remembers it).
    let download = download_as(link, cfg, Operation::VerifyDownload, progress).await?;
    let home_skipped = link.vehicle().flavor == Some(Autopilot::Ardupilot) && !items.is_empty();
    let compared = compare_missions(items, &download.items, home_skipped)?;
    Ok(VerifyReport {
        upload,
        download,
        compared,
        home_skipped,
    })
}

fn f32_text(v: f32) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v}")
    }
}

/// The first field (in the order of [`MissionItem::same_as`]) where `a` and `b`
/// differ, with both values as text; `None` when they describe the same step.
pub fn first_difference(
    a: &MissionItem,
    b: &MissionItem,
) -> Option<(&'static str, String, String)> {
    fn feq(a: f32, b: f32) -> bool {
        (a.is_nan() && b.is_nan()) || a == b
    }
    macro_rules! int {
        ($f:ident) => {
            if a.$f != b.$f {
                return Some((stringify!($f), a.$f.to_string(), b.$f.to_string()));
            }
        };
    }
    macro_rules! float {
        ($f:ident) => {
            if !feq(a.$f, b.$f) {
                return Some((stringify!($f), f32_text(a.$f), f32_text(b.$f)));
            }
        };
    }
    int!(seq);
    int!(frame);
    int!(command);
    int!(autocontinue);
    float!(param1);
    float!(param2);
    float!(param3);
    float!(param4);
    int!(x);
    int!(y);
    float!(z);
    if !a.same_as(b) {
        // `same_as` grew a field this function does not know yet.
        return Some(("an unlisted field", format!("{a:?}"), format!("{b:?}")));
    }
    None
}

/// Compares item by item with [`MissionItem::same_as`]; with `skip_home`, item 0
/// (ArduPilot's home, rewritten by the vehicle) is left out. Returns the number
/// of items compared; a difference is an error naming the first differing seq
/// and field.
pub fn compare_missions(
    uploaded: &[MissionItem],
    on_vehicle: &[MissionItem],
    skip_home: bool,
) -> Result<usize, LinkError> {
    if skip_home && uploaded.is_empty() && on_vehicle.len() <= 1 {
        // ArduPilot always keeps its home item: an empty upload leaves just that.
        return Ok(0);
    }
    if uploaded.len() != on_vehicle.len() {
        return Err(LinkError::VerifyCount {
            uploaded: uploaded.len(),
            on_vehicle: on_vehicle.len(),
        });
    }
    let skip = usize::from(skip_home && !uploaded.is_empty());
    let mut compared = 0;
    for (u, v) in uploaded.iter().zip(on_vehicle).skip(skip) {
        if !u.same_as(v) {
            let (field, a, b) = first_difference(u, v).unwrap_or((
                "an unlisted field",
                String::new(),
                String::new(),
            ));
            return Err(LinkError::VerifyMismatch {
                seq: u.seq,
                field,
                uploaded: a,
                on_vehicle: b,
            });
        }
        compared += 1;
    }
    Ok(compared)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: 3,
            command: 16,
            current: 0,
            autocontinue: 1,
            param1: 0.0,
            param2: f32::NAN,
            param3: 0.0,
            param4: f32::NAN,
            x: 1_000 + i32::from(seq),
            y: 2_000,
            z: 30.0,
            mission_type: 0,
        }
    }

    #[test]
    fn equal_missions_pass() {
        let a: Vec<_> = (0..4).map(item).collect();
        assert_eq!(compare_missions(&a, &a.clone(), false).unwrap(), 4);
        assert_eq!(compare_missions(&a, &a.clone(), true).unwrap(), 3);
        assert_eq!(compare_missions(&[], &[], true).unwrap(), 0);
        assert_eq!(
            compare_missions(&[], &a[..1], true).unwrap(),
            0,
            "ArduPilot keeps home"
        );
        assert!(compare_missions(&[], &a[..1], false).is_err());
    }

    #[test]
    fn mismatch_names_seq_and_field() {
        let a: Vec<_> = (0..4).map(item).collect();
        let mut b = a.clone();
        b[2].z = 31.5;
        b[3].x = 7;
        let e = compare_missions(&a, &b, false).unwrap_err();
        assert_eq!(e.exit_code(), 5);
        match &e {
            LinkError::VerifyMismatch {
                seq: 2,
                field: "z",
                uploaded,
                on_vehicle,
            } => {
                assert_eq!((uploaded.as_str(), on_vehicle.as_str()), ("30", "31.5"));
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("item 2 differs in z"), "{e}");
        let mut c = a.clone();
        c[1].param2 = 0.0;
        let e = compare_missions(&a, &c, false).unwrap_err();
        assert!(e.to_string().contains("param2: uploaded NaN"), "{e}");
    }

    #[test]
    fn home_skipped_only_on_request() {
        let a: Vec<_> = (0..3).map(item).collect();
        let mut b = a.clone();
        b[0].x = 123;
        b[0].z = 488.0;
        assert!(compare_missions(&a, &b, true).is_ok());
        assert!(matches!(
            compare_missions(&a, &b, false),
            Err(LinkError::VerifyMismatch {
                seq: 0,
                field: "x",
                ..
            })
        ));
    }

    #[test]
    fn count_mismatch() {
        let a: Vec<_> = (0..3).map(item).collect();
        let e = compare_missions(&a, &a[..2], true).unwrap_err();
        assert!(matches!(
            e,
            LinkError::VerifyCount {
                uploaded: 3,
                on_vehicle: 2
            }
        ));
        assert_eq!(e.exit_code(), 5);
    }

    /// The future must be `Send` (the binary may run it on any runtime).
    #[allow(dead_code)]
    fn future_is_send(link: &Link, items: &[MissionItem], cfg: &TransferConfig) {
        fn send<T: Send>(_: T) {}
        send(upload_and_verify(link, items, cfg));
    }

    #[test]
    fn current_is_not_compared() {
        let a = item(1);
        let mut b = a.clone();
        b.current = 1;
        assert_eq!(first_difference(&a, &b), None);
    }
}
