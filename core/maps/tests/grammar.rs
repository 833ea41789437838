//! The descriptor string grammar and the weight rules.
#![allow(clippy::unwrap_used)]

use dynmesh_maps::{DescriptorSpec, Family, SpecError};

fn shares(s: &str) -> Vec<(Family, f64)> {
    DescriptorSpec::parse(s).unwrap().shares().unwrap()
}

fn close(a: &[(Family, f64)], b: &[(Family, f64)]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for ((fa, wa), (fb, wb)) in a.iter().zip(b) {
        assert_eq!(fa, fb);
        assert!((wa - wb).abs() < 1e-14, "{a:?} vs {b:?}");
    }
}

#[test]
fn every_form() {
    use Family::*;
    close(&shares("WKS"), &[(Wks, 1.0)]);
    close(&shares("HKS"), &[(Hks, 1.0)]);
    close(&shares(" mks "), &[(Mks, 1.0)]);
    close(
        &shares("WKS+HKS+MKS"),
        &[(Wks, 1.0 / 3.0), (Hks, 1.0 / 3.0), (Mks, 1.0 / 3.0)],
    );
    close(&shares("0.7*WKS + 0.3*MKS"), &[(Wks, 0.7), (Mks, 0.3)]);
    close(
        &shares("0.5*WKS + 0.3*MKS + 0.2*XYZ"),
        &[(Wks, 0.5), (Mks, 0.3), (Xyz, 0.2)],
    );
    // unweighted families share the rest
    close(
        &shares("0.4*WKS + HKS + NRM"),
        &[(Wks, 0.4), (Hks, 0.3), (Nrm, 0.3)],
    );
    // all weighted, sum below one: renormalised
    close(&shares("0.6*WKS+0.2*HKS"), &[(Wks, 0.75), (Hks, 0.25)]);
    // exponent with a '+' sign is part of the number
    close(&shares("1e-1*WKS + 9e-1*HKS"), &[(Wks, 0.1), (Hks, 0.9)]);
    close(&shares("5e-1*WKS + HKS"), &[(Wks, 0.5), (Hks, 0.5)]);
    close(&shares("0.5e+0*WKS + HKS"), &[(Wks, 0.5), (Hks, 0.5)]);
    // zero weight drops the family
    close(&shares("0*HKS + WKS"), &[(Wks, 1.0)]);
    // list and dict strings
    close(&shares("['WKS','HKS']"), &[(Wks, 0.5), (Hks, 0.5)]);
    close(&shares("[\"WKS\", MKS]"), &[(Wks, 0.5), (Mks, 0.5)]);
    close(
        &shares("{'WKS': 0.7, 'MKS': 0.3}"),
        &[(Wks, 0.7), (Mks, 0.3)],
    );
    close(
        &shares("{'WKS': 0.7, 'HKS': 0.3}"),
        &[(Wks, 0.7), (Hks, 0.3)],
    );
    close(
        &shares("{'WKS': 0.4, 'HKS': None, 'XYZ': null}"),
        &[(Wks, 0.4), (Hks, 0.3), (Xyz, 0.3)],
    );
    // programmatic list / dict
    let s = DescriptorSpec::from_weights(vec![(Wks, None), (Hks, None)]).unwrap();
    close(&s.shares().unwrap(), &[(Wks, 0.5), (Hks, 0.5)]);
    let s = DescriptorSpec::from_weights(vec![(Wks, Some(0.7)), (Mks, Some(0.3))]).unwrap();
    close(&s.shares().unwrap(), &[(Wks, 0.7), (Mks, 0.3)]);
    assert_eq!(s.terms(), &[(Wks, Some(0.7)), (Mks, Some(0.3))]);
    let parsed: DescriptorSpec = "0.7*WKS+0.3*MKS".parse().unwrap();
    assert_eq!(parsed, s);
}

fn err(s: &str) -> SpecError {
    DescriptorSpec::parse(s).unwrap_err()
}

#[test]
fn every_error_names_token_and_position() {
    assert_eq!(
        err("WKS + FOO"),
        SpecError::UnknownFamily {
            token: "FOO".into(),
            position: 6
        }
    );
    assert_eq!(
        err("0.5*WKX"),
        SpecError::UnknownFamily {
            token: "WKX".into(),
            position: 4
        }
    );
    assert_eq!(
        err("['WKS', 'ABC']"),
        SpecError::UnknownFamily {
            token: "ABC".into(),
            position: 9
        }
    );
    assert_eq!(
        err("{'WKS': 0.5, 'QQ': 0.5}"),
        SpecError::UnknownFamily {
            token: "QQ".into(),
            position: 14
        }
    );
    assert_eq!(
        err("WKS + -0.3*MKS"),
        SpecError::NegativeWeight {
            token: "-0.3".into(),
            position: 6
        }
    );
    assert_eq!(
        err("{'WKS': -1}"),
        SpecError::NegativeWeight {
            token: "-1".into(),
            position: 8
        }
    );
    assert!(
        matches!(err("0.7*WKS + 0.5*MKS"), SpecError::WeightsAboveOne { sum } if (sum - 1.2).abs() < 1e-12)
    );
    assert!(matches!(
        err("{'WKS': 0.9, 'HKS': 0.9}"),
        SpecError::WeightsAboveOne { .. }
    ));
    assert!(matches!(
        err("0.7*WKS + 0.3*MKS + HKS"),
        SpecError::NoShareLeft { .. }
    ));
    assert_eq!(err("0*WKS"), SpecError::ZeroTotal);
    assert_eq!(
        err("WKS + + HKS"),
        SpecError::Malformed {
            token: "".into(),
            position: 6,
            reason: "empty term around '+'"
        }
    );
    assert_eq!(
        err("WKS+"),
        SpecError::Malformed {
            token: "".into(),
            position: 4,
            reason: "empty term around '+'"
        }
    );
    assert_eq!(
        err("abc*WKS"),
        SpecError::Malformed {
            token: "abc".into(),
            position: 0,
            reason: "weight is not a number"
        }
    );
    assert_eq!(
        err("0.2*inf*WKS"),
        SpecError::Malformed {
            token: "0.2*inf*WKS".into(),
            position: 0,
            reason: "expected FAMILY or weight*FAMILY"
        }
    );
    assert_eq!(
        err("inf*WKS"),
        SpecError::Malformed {
            token: "inf".into(),
            position: 0,
            reason: "weight is not finite"
        }
    );
    assert_eq!(
        err(" *WKS"),
        SpecError::Malformed {
            token: "".into(),
            position: 1,
            reason: "missing weight"
        }
    );
    assert_eq!(
        err("0.5* "),
        SpecError::Malformed {
            token: "".into(),
            position: 4,
            reason: "missing family name"
        }
    );
    assert_eq!(
        err("['WKS"),
        SpecError::Malformed {
            token: "['WKS".into(),
            position: 0,
            reason: "unclosed list or dictionary"
        }
    );
    assert_eq!(
        err("['WKS', 'HKS]"),
        SpecError::Malformed {
            token: "'HKS".into(),
            position: 8,
            reason: "unbalanced quote"
        }
    );
    assert_eq!(
        err("['WKS',,'HKS']"),
        SpecError::Malformed {
            token: "".into(),
            position: 7,
            reason: "empty item"
        }
    );
    assert_eq!(
        err("{'WKS' 0.5}"),
        SpecError::Malformed {
            token: "'WKS' 0.5".into(),
            position: 1,
            reason: "expected 'FAMILY': weight"
        }
    );
    assert_eq!(
        err("WKS + HKS + WKS"),
        SpecError::Duplicate {
            family: Family::Wks,
            position: 12
        }
    );
    assert_eq!(err(""), SpecError::Empty);
    assert_eq!(err("   "), SpecError::Empty);
    assert_eq!(err("[]"), SpecError::Empty);
    // from_weights: positions are item indices
    assert_eq!(
        DescriptorSpec::from_weights(vec![(Family::Wks, None), (Family::Hks, Some(-0.5))]),
        Err(SpecError::NegativeWeight {
            token: "-0.5".into(),
            position: 1
        })
    );
    assert_eq!(
        DescriptorSpec::from_weights(vec![(Family::Wks, None), (Family::Wks, None)]),
        Err(SpecError::Duplicate {
            family: Family::Wks,
            position: 1
        })
    );
    assert_eq!(DescriptorSpec::from_weights(vec![]), Err(SpecError::Empty));
    // messages name the token
    assert!(err("WKS + FOO").to_string().contains("'FOO' at position 6"));
}

#[test]
fn xyz_share_of_the_extrinsic_mode() {
    use Family::*;
    let s = DescriptorSpec::parse("0.6*WKS + 0.4*MKS").unwrap();
    close(
        &s.with_xyz_share(0.3).unwrap().shares().unwrap(),
        &[(Wks, 0.42), (Mks, 0.28), (Xyz, 0.3)],
    );
    let with = DescriptorSpec::parse("WKS+XYZ").unwrap();
    assert_eq!(with.with_xyz_share(0.3).unwrap(), with);
    assert_eq!(s.with_xyz_share(0.0).unwrap(), s);
}
